//! The dynamics of a URDF chain at given states, for the Pinocchio comparison of
//! tests/test_urdf.py: `urdf_dynamics URDF BASE TIP` reads lines of 4n numbers
//! (q, qdot, qddot, tau) from stdin and prints, per line, rnea(q, qdot, qddot) (n), the forward
//! dynamics qddot(q, qdot, tau) (n) and M(q) (n x n, row by row), with gravity (0, 0, -9.81).

use nalgebra::Vector3;
use std::io::BufRead;
use urdf_chain::SerialChain;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, path, base, tip] = &args[..] else {
        return Err("usage: urdf_dynamics URDF BASE TIP".into());
    };
    let chain = SerialChain::from_urdf(&std::fs::read_to_string(path)?, Some(base), tip)?;
    let n = chain.joints.len();
    let g = Vector3::new(0.0, 0.0, -9.81);
    println!("{}", chain.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(" "));
    for line in std::io::stdin().lock().lines() {
        let v: Vec<f64> = line?.split_whitespace().map(str::parse).collect::<Result<_, _>>()?;
        if v.len() != 4 * n {
            return Err(format!("expected {} numbers, got {}", 4 * n, v.len()).into());
        }
        let (q, rest) = v.split_at(n);
        let (qd, rest) = rest.split_at(n);
        let (qdd, tau) = rest.split_at(n);
        let mut out: Vec<f64> = chain.rnea(q, qd, qdd, g).iter().copied().collect();
        out.extend(chain.forward_dynamics(q, qd, tau, g).ok_or("M(q) is not positive definite")?.iter());
        let m = chain.mass_matrix(q);
        out.extend((0..n).flat_map(|r| (0..n).map(move |c| (r, c))).map(|(r, c)| m[(r, c)]));
        println!("{}", out.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(" "));
    }
    Ok(())
}
