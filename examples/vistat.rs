use std::time::Instant;
use ilirl::experiment::env::{EnvName, Variant, build_task};
use ilirl::irl::{SoftViParams, SoftSolver};
use ilirl::irl::occupancy::*;
use ilirl::irl::soft_vi::fill_policy_matrix;
use rand::Rng;
fn main() {
    let sv = SoftViParams::default().check().unwrap();
    let task = build_task(EnvName::Grid1, Variant::default(), sv, 0).unwrap();
    let mdp = &task.mdp;
    let mut r = ilirl::seed::stream(1, "w0", 0);
    let mut w: Vec<f64> = (0..16).map(|_| r.gen_range(-1.0..1.0)).collect();
    let mut solver = SoftSolver::new(mdp, sv);
    let t0 = Instant::now();
    let n=200;
    for i in 0..n { solver.reset(); solver.solve(&mdp.reward(&w)).unwrap(); if i==0 {println!("cold stats {:?}", solver.stats());} }
    println!("cold newton {:?}/solve", t0.elapsed()/n);
    let sw = SoftViParams { method: ilirl::irl::SoftMethod::Sweeps, ..Default::default() }.check().unwrap();
    let mut s2 = SoftSolver::new(mdp, sw);
    let t0 = Instant::now();
    for _ in 0..20 { s2.reset(); s2.solve(&mdp.reward(&w)).unwrap(); }
    println!("cold sweeps {:?}/solve {:?}", t0.elapsed()/20, s2.stats());
    // warm: perturb w by 1/t
    let t0 = Instant::now();
    let mut tot = (0,0);
    for t in 1..=100 { for k in 0..16 { w[k] += 0.5/(t as f64) * ((k*7+t) as f64).sin(); } solver.solve(&mdp.reward(&w)).unwrap(); let s=solver.stats(); tot.0+=s.bellman_evaluations; tot.1+=s.factorisations; }
    println!("warm 100 solves {:?} bellman {} factor {}", t0.elapsed(), tot.0, tot.1);
    let pol = solver.policy().to_vec();
    let mut p = vec![0.0; mdp.policy_pattern().1.len()];
    fill_policy_matrix(mdp, &pol, &mut p);
    let mut b = mdp.start().to_vec(); b.iter_mut().for_each(|x| *x = 0.0); b[45] = 1.0;
    let t0 = Instant::now();
    for _ in 0..1000 { let v = visitation_finite(mdp, &p, &[mdp.start(), &b], 40); std::hint::black_box(features_from_visitation(mdp,&pol,&v[0])); std::hint::black_box(features_from_visitation(mdp,&pol,&v[1])); }
    println!("visitation 2 starts + 2 mu: {:?}", t0.elapsed()/1000);
    let t0 = Instant::now();
    for _ in 0..1000 { std::hint::black_box(mdp.reward(&w)); }
    println!("reward: {:?}", t0.elapsed()/1000);
    let t0 = Instant::now();
    for _ in 0..1000 { fill_policy_matrix(mdp, &pol, &mut p); }
    println!("fill P: {:?}", t0.elapsed()/1000);
}
