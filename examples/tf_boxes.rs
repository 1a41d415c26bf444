//! Prints the derived final-time boxes of scenario files: the whole
//! method's, and phase 2's from the AUV at rest and the UAAV at its
//! phase-1 contact with the default seed.
use uaav_auv_bench::harness::{planner_track, run_two_phase, Overrides, RunSettings};
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::final_time_box::{phase2_box, whole_box};

fn main() {
    for path in std::env::args().skip(1) {
        let s = Scenario::load(path.as_ref()).expect("a valid scenario");
        let whole = whole_box(&s, &planner_track(&s, 0.0).track);
        let r = run_two_phase(&s, &RunSettings::new(&s, &Overrides::default())).unwrap();
        let phase2 = r.outcome.tf1.map(|tf1| {
            let start = (
                &r.phases[0].samples.last().unwrap().uaav,
                &s.auv.start.state(),
            );
            (
                tf1,
                phase2_box(&s, start, tf1, &planner_track(&s, tf1).track),
            )
        });
        println!(
            "{}: whole tf in {whole:.2?}; phase 2 from tf1, tf2 in {phase2:.2?}",
            s.name
        );
    }
}
