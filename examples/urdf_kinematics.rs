//! The kinematics of a URDF chain at given configurations, for the Pinocchio comparison of
//! tests/test_urdf.py: `urdf_kinematics URDF BASE TIP` reads lines of 2n numbers
//! (q, then qdot) from stdin and prints, per line, x (l), J (l x n, row by row) and Jdot qdot
//! (l) of the position task (l = 3), then the same of the pose task (l = 6).

use faer::Mat;
use mfosc::kinematics::Kinematics;
use mfosc::urdf::{PoseChain, SerialChain};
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
        let mut out = Vec::new();
        let pose = PoseChain(chain.clone());
        for task in [&chain as &dyn Kinematics, &pose] {
            let l = task.dof();
            let mut x = vec![0.0; l];
            task.forward(q, &mut x);
            let (mut j, mut jd) = (Mat::zeros(l, n), Mat::zeros(l, n));
            task.jacobian(q, j.as_mut());
            task.jacobian_dot(q, qd, jd.as_mut());
            out.extend(x);
            out.extend((0..l).flat_map(|r| (0..n).map(move |c| (r, c))).map(|(r, c)| j[(r, c)]));
            out.extend((0..l).map(|r| (0..n).map(|c| jd[(r, c)] * qd[c]).sum::<f64>()));
        }
        println!("{}", out.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(" "));
    }
    Ok(())
}
