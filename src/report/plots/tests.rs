//! Tests of the figures: real runs drawn, byte-identical on repeat.

use super::*;
use crate::harness::{refine_two_phase, run_two_phase, Overrides, RunSettings};
use std::path::Path;
use std::sync::OnceLock;

/// A real run on the static scenario with `overrides`: its PSO record
/// and the refined one.
fn solve(name: &str, overrides: &Overrides) -> (Scenario, RunRecord, RunRecord) {
    let file = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(Path::new(&file)).unwrap();
    let settings = RunSettings::new(&s, overrides);
    let pso = run_two_phase(&s, &settings).unwrap();
    let refined = refine_two_phase(&s, &settings, &pso).unwrap();
    (s, pso, refined)
}

/// A small run, shared by the tests. Seed 34 is one whose 20 × 10 swarm
/// ends phase 1 feasible (phase 2 is solved only from a feasible phase
/// 1), so that both phases and the refinement are drawn. The swarm follows
/// the whole swarm's best: in 10 iterations the default rings spread it
/// too slowly (no seed of 0–59 then reaches phase 2).
fn runs() -> &'static (Scenario, RunRecord, RunRecord) {
    static RUNS: OnceLock<(Scenario, RunRecord, RunRecord)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let runs = solve(
            "static",
            &Overrides {
                seed: Some(34),
                swarm_size: Some(20),
                iterations: Some(10),
                neighbourhood: Some(0),
                phase2_neighbourhood: Some(0),
                ..Overrides::default()
            },
        );
        assert_eq!(
            runs.1.phases.len(),
            2,
            "the small run's phase 1 is feasible"
        );
        runs
    })
}

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Polylines stroked in `c`.
fn polylines_in(svg: &str, c: RGBColor) -> usize {
    let stroke = format!("stroke=\"{}\"", hex(c));
    svg.split("<polyline")
        .skip(1)
        .filter(|e| e[..e.find("/>").unwrap_or(e.len())].contains(&stroke))
        .count()
}

/// Looks like a whole SVG document: one root, balanced text elements,
/// no non-finite coordinates.
fn well_formed(svg: &str) {
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<svg").count(), 1);
    assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
    assert!(svg.matches("<text").count() > 5, "axes carry labels");
    assert!(
        !svg.contains("NaN") && !svg.contains("inf"),
        "non-finite value written"
    );
}

/// Same input, same bytes.
fn deterministic(f: impl Fn() -> Res<String>) -> String {
    let (a, b) = (f().unwrap(), f().unwrap());
    assert!(a == b, "two renderings differ");
    well_formed(&a);
    a
}

#[test]
fn paths_draw_both_vehicles_in_both_planes() {
    let (s, pso, refined) = runs();
    for record in [pso, refined] {
        let svg = deterministic(|| paths_svg(record, s));
        // Each vehicle's path in at least the two overview panels.
        assert!(polylines_in(&svg, UAAV_COLOR) >= 2, "UAAV path");
        assert!(polylines_in(&svg, AUV_COLOR) >= 2, "AUV path");
        // Two debris spheres in two overview panels.
        assert!(polylines_in(&svg, DEBRIS_COLOR) >= 4, "debris sections");
        assert!(polylines_in(&svg, WATER_COLOR) >= 1, "water surface");
        for text in [
            "xOy",
            "xOz",
            "z (m, positive down)",
            "target centre at the strike",
        ] {
            assert!(svg.contains(text), "missing {text}");
        }
        assert!(
            !svg.contains("target track"),
            "a static target has no track"
        );
    }
    let mut moving = s.clone();
    moving.target.velocity_mps = [2.0, -1.0, 0.0];
    let svg = deterministic(|| paths_svg(refined, &moving));
    assert!(svg.contains("target track (true)"));
}

#[test]
fn states_draw_seven_quantities_for_both_vehicles() {
    let (_, _, refined) = runs();
    let svg = deterministic(|| states_svg(refined));
    // One curve per panel, and the legend's swatch.
    assert_eq!(polylines_in(&svg, UAAV_COLOR), 7 + 1);
    assert_eq!(polylines_in(&svg, AUV_COLOR), 7 + 1);
    for q in &QUANTITIES {
        assert!(svg.contains(q.unit), "missing {}", q.unit);
    }
}

#[test]
fn distance_marks_d_safe_and_d_com() {
    let (s, _, refined) = runs();
    let svg = deterministic(|| distance_svg(refined, s));
    assert!(svg.contains("d_safe = 10 m") && svg.contains("d_com = 50 m"));
    // The curve and its legend swatch.
    assert_eq!(polylines_in(&svg, PALETTE[1]), 2, "one distance curve");
}

#[test]
fn convergence_shows_pso_and_sqp() {
    let (_, pso, refined) = runs();
    let svg = deterministic(|| convergence_svg(pso));
    assert!(svg.contains("no SQP refinement"));
    let svg = deterministic(|| convergence_svg(refined));
    let n = refinements(refined).len();
    assert!(n >= 1, "the refined run has a refinement");
    assert_eq!(svg.matches("max violation orange").count(), n);
    assert_eq!(
        polylines_in(&svg, PALETTE[2]),
        n,
        "one violation curve each"
    );
}

#[test]
fn gap_plot_handles_empty_and_non_positive_gaps() {
    let empty = deterministic(|| gap_across_seeds_svg(&[]));
    assert!(empty.contains("no data"));
    deterministic(|| gap_across_seeds_svg(&[("pso".into(), vec![])]));
    let series = vec![
        ("pso".to_string(), vec![310.0, 42.5, f64::NAN, 120.0]),
        ("pso+sqp".to_string(), vec![0.0, -1e-9, 3e-5, 1e-3]),
        ("none".to_string(), vec![f64::NAN, f64::INFINITY]),
    ];
    let svg = deterministic(|| gap_across_seeds_svg(&series));
    assert!(svg.contains("drawn at 1e-7 m"));
    assert!(svg.contains("pso+sqp (n = 4"));
    assert!(svg.contains("2 missing"));
}

#[test]
fn a_run_without_samples_still_plots() {
    let (s, pso, _) = runs();
    let mut bare = pso.clone();
    for p in &mut bare.phases {
        p.samples.clear();
        p.history.clear();
    }
    for svg in [
        paths_svg(&bare, s),
        states_svg(&bare),
        distance_svg(&bare, s),
        convergence_svg(&bare),
    ] {
        well_formed(&svg.unwrap());
    }
}

#[test]
fn clipping_keeps_the_inside_parts() {
    let win = (0.0..10.0, 0.0..10.0);
    let parts = clip_polyline(
        &[(-5.0, 5.0), (5.0, 5.0), (5.0, 20.0), (8.0, 5.0), (9.0, 5.0)],
        &win,
    );
    assert_eq!(parts.len(), 2, "{parts:?}");
    assert_eq!(parts[0], vec![(0.0, 5.0), (5.0, 5.0), (5.0, 10.0)]);
    assert_eq!(parts[1].last(), Some(&(9.0, 5.0)));
    assert!(clip_polyline(&[(20.0, 20.0), (30.0, 30.0)], &win).is_empty());
    assert!(clip_polyline(&[(1.0, 1.0), (f64::NAN, 2.0)], &win).is_empty());
}

/// With `UAAV_PLOTS_DIR` set, solves the static scenario with its own
/// settings and writes one of each figure there to look at.
#[test]
fn writes_samples_when_asked() {
    let Some(dir) = std::env::var_os("UAAV_PLOTS_DIR") else {
        return;
    };
    let (s, pso, refined) = &solve("static", &Overrides::default());
    let (moving, _, moving_refined) = &solve("moving-known", &Overrides::default());
    let dir = Path::new(&dir);
    let gaps = vec![
        ("pso".to_string(), vec![310.0, 42.5, f64::NAN, 120.0, 95.0]),
        ("pso+sqp".to_string(), vec![0.0, -1e-9, 3e-5, 1e-3, 2e-6]),
    ];
    let figures = [
        ("paths", paths_svg(refined, s)),
        ("paths-pso", paths_svg(pso, s)),
        ("paths-moving", paths_svg(moving_refined, moving)),
        ("states", states_svg(refined)),
        ("distance", distance_svg(refined, s)),
        ("convergence", convergence_svg(refined)),
        ("gap", gap_across_seeds_svg(&gaps)),
    ];
    for (name, svg) in figures {
        let path = dir.join(format!("{name}.svg"));
        super::super::write_atomic(&path, svg.unwrap().as_bytes()).unwrap();
    }
}
