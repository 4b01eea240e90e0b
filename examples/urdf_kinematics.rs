//! The kinematics of a URDF chain at given configurations, for the Pinocchio comparison of
//! tests/test_urdf.py: `urdf_kinematics URDF BASE TIP` reads lines of 2n numbers
//! (q, then qdot) from stdin and prints, per line, x (3), J (3 x n, row by row) and Jdot qdot (3).

use faer::Mat;
use mfosc::kinematics::Kinematics;
use mfosc::urdf::SerialChain;
use std::io::BufRead;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, path, base, tip] = &args[..] else {
        return Err("usage: urdf_kinematics URDF BASE TIP".into());
    };
    let chain = SerialChain::from_urdf(&std::fs::read_to_string(path)?, Some(base), tip)?;
    let n = chain.joints();
    println!("{}", chain.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(" "));
    for line in std::io::stdin().lock().lines() {
        let v: Vec<f64> = line?.split_whitespace().map(str::parse).collect::<Result<_, _>>()?;
        if v.len() != 2 * n {
            return Err(format!("expected {} numbers, got {}", 2 * n, v.len()).into());
        }
        let (q, qd) = v.split_at(n);
        let mut x = [0.0; 3];
        chain.forward(q, &mut x);
        let (mut j, mut jd) = (Mat::zeros(3, n), Mat::zeros(3, n));
        chain.jacobian(q, j.as_mut());
        chain.jacobian_dot(q, qd, jd.as_mut());
        let mut out: Vec<f64> = x.to_vec();
        out.extend((0..3).flat_map(|r| (0..n).map(move |c| (r, c))).map(|(r, c)| j[(r, c)]));
        out.extend((0..3).map(|r| (0..n).map(|c| jd[(r, c)] * qd[c]).sum::<f64>()));
        println!("{}", out.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(" "));
    }
    Ok(())
}
