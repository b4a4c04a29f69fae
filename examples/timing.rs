use std::time::Instant;
use ilirl::experiment::env::{EnvName, Variant, build_task};
use ilirl::irl::{LearningRate, SoftViParams};
use ilirl::teach::{FeatureEstimate, Strategy, Teacher, TrainConfig, train};
use rand::Rng;
fn main() {
    let sv = SoftViParams::default().check().unwrap();
    for env in EnvName::ALL {
        let t0 = Instant::now();
        let task = build_task(env, Variant::default(), sv, 0).unwrap();
        println!("{} task built in {:?}", env.name(), t0.elapsed());
        let cfg = TrainConfig { soft_vi: sv, estimate: FeatureEstimate::Exact, rate: LearningRate::InverseT, keep_weights: false, learner_start: if std::env::var("GLOBAL").is_ok() { ilirl::teach::LearnerStart::Global } else { Default::default() } };
        for strat in [Strategy::Teacher(Teacher::Random), Strategy::Teacher(Teacher::Reward), Strategy::Teacher(Teacher::Probability), Strategy::Teacher(Teacher::AntiReward), Strategy::SelfPaced{lambda_step:0.01}, Strategy::SelfPaced{lambda_step:1.0}, Strategy::Batch, Strategy::Omniscient] {
            let t0 = Instant::now();
            let mut fe = 0.0; let mut re = 0.0; let runs = 10;
            for i in 0..runs {
                let mut r = ilirl::seed::stream(1, "w0", i);
                let w0: Vec<f64> = (0..task.mdp.n_features()).map(|_| r.gen_range(-1.0..1.0)).collect();
                let h = train(&task, strat, w0, &cfg, &mut ilirl::seed::stream(1,"order",i), &mut ilirl::seed::stream(1,"mc",i)).unwrap();
                fe += h.feature_error.last().unwrap(); re += h.reward_error.last().unwrap();
            }
            println!("  {:12} {:8.2} ms/run  final fe {:.4} re {:.4}", strat.name(), t0.elapsed().as_secs_f64()*1000.0/runs as f64, fe/runs as f64, re/runs as f64);
        }
    }
}
