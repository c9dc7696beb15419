//! Paper Fig. 3's contrast between the GP and the GGP on the B, measured on the sampled fields.

use simple_bimanual::experiment::vector_fields::{fields, write_all, FieldParams};
use simple_bimanual::policy::letters;

#[test]
fn gp_fades_away_from_the_data_while_the_ggp_keeps_pointing_back() {
    let demo = letters::letter_b();
    let params = FieldParams::default();
    let all = fields(&demo, &params).unwrap();
    let gp = all.iter().find(|f| f.name == "gp").unwrap();
    let ggp = all.iter().find(|f| f.name == "ggp").unwrap();
    let step = 1.5 * 3.0 / demo.len() as f64; // order of one sample spacing
    let norm = |s: &[f64; 5]| s[2].hypot(s[3]);
    let dist = |s: &[f64; 5]| {
        demo.positions
            .iter()
            .map(|p| (p[0] - s[0]).hypot(p[1] - s[1]))
            .fold(f64::INFINITY, f64::min)
    };
    // Far from the letter (more than 4 GP length scales, 0.2, away) the GP's mean step vanishes
    // toward its prior mean 0; the GGP still points back to the trajectory with full length.
    let far: Vec<usize> = (0..gp.samples.len())
        .filter(|&i| dist(&gp.samples[i]) > 0.2)
        .collect();
    assert!(far.len() > 5, "{}", far.len());
    for &i in &far {
        assert!(
            norm(&gp.samples[i]) < 0.05 * step,
            "GP at {:?}",
            &gp.samples[i][..2]
        );
        assert!(
            norm(&ggp.samples[i]) > dist(&ggp.samples[i]) * 0.9,
            "GGP at {:?}",
            &ggp.samples[i][..2]
        );
        // and its uncertainty is the kernel's distance to the nearest node: for the pose-only
        // GGP with the negative-exponential kernel, σ = 1 − exp(−d / λ_x) (eq. 6).
        let expected = 1.0 - (-dist(&ggp.samples[i]) / params.policy.lambda_pose).exp();
        assert!(
            (ggp.samples[i][4] - expected).abs() < 1e-9,
            "σ {} at distance {} (expected {expected})",
            ggp.samples[i][4],
            dist(&ggp.samples[i])
        );
    }
}

#[test]
fn writes_identical_bytes_twice() {
    let base = std::env::temp_dir().join(format!("simple-fields-{}", std::process::id()));
    let demo = letters::letter_b();
    for d in ["a", "b"] {
        write_all(&base.join(d), &demo, "builtin:B", &FieldParams::default()).unwrap();
    }
    for name in [
        "field.csv",
        "demo.csv",
        "manifest.json",
        "gp_vs_ggp.svg",
        "gp_vs_ggp.png",
        "time_belief.svg",
        "time_belief.png",
    ] {
        let a = std::fs::read(base.join("a").join(name)).unwrap();
        let b = std::fs::read(base.join("b").join(name)).unwrap();
        assert!(a == b, "{name} differs");
    }
    std::fs::remove_dir_all(&base).unwrap();
}
