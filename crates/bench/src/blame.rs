//! The referee's rule for which misses a fault event caused: the same throw without it,
//! for the same estimator, is caught.

use catchbench_scene::Scene;

use crate::faults::FaultEvents;
use crate::record::{MissReason, ThrowRecord};

/// Blames each missed record on the first event of its throw (its `fault_events`)
/// without which the same throw, for the same estimator, is caught (`rerun(scene, i)`
/// runs it for estimator `i`). A miss that no single event's absence mends keeps its
/// reason; the detail keeps the mechanism. A throw without events costs nothing.
pub(crate) fn blame_fault_events<E>(
    scene: &Scene,
    records: &mut [ThrowRecord],
    mut rerun: impl FnMut(&Scene, usize) -> Result<bool, E>,
) -> Result<(), E> {
    for (i, record) in records.iter_mut().enumerate() {
        if record.caught || record.fault_events.is_none() {
            continue;
        }
        for (reason, what, without) in &without_each_event(&record.fault_events, scene) {
            if rerun(without, i)? {
                let mechanism = record.miss_reason.map_or("a miss", MissReason::as_str);
                let detail = record
                    .miss_detail
                    .take()
                    .map_or(String::new(), |d| format!(": {d}"));
                record.miss_detail = Some(format!(
                    "the same throw without {what} is caught ({mechanism}{detail})"
                ));
                record.miss_reason = Some(*reason);
                break;
            }
        }
    }
    Ok(())
}

/// Each event that happened, with its miss reason, what it is called, and the scene
/// without it (the same throw's other draws unchanged: each fault has its own stream).
fn without_each_event(
    events: &FaultEvents,
    scene: &Scene,
) -> Vec<(MissReason, &'static str, Scene)> {
    let mut out = Vec::new();
    if events.frames_lost > 0 {
        let mut s = scene.clone();
        s.cameras.a.drop_probability = None;
        out.push((MissReason::FramesLost, "the lost frames", s));
    }
    if events.late_edges > 0 {
        let mut s = scene.clone();
        s.barriers.late_edge_probability = None;
        out.push((MissReason::LateBarrierEdge, "the late barrier edge", s));
    }
    if events.frames_hidden > 0 {
        let mut s = scene.clone();
        s.cameras.a.sees_gripper = false;
        out.push((
            MissReason::HiddenByGripper,
            "the gripper in camera A's view",
            s,
        ));
    }
    if events.light_step_s.is_some() {
        let mut s = scene.clone();
        s.cameras.a.light_step_probability = None;
        out.push((MissReason::LightingChange, "the lighting's step", s));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn missed(reason: MissReason) -> ThrowRecord {
        ThrowRecord {
            miss_reason: Some(reason),
            ..ThrowRecord::default()
        }
    }

    /// Each missed record is re-run without each event in turn, the first that mends it
    /// takes the blame; a caught record is never re-run; a miss no single event mends
    /// keeps its reason.
    #[test]
    fn a_miss_is_blamed_on_the_first_event_whose_absence_mends_it() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes/paper-device-a.toml");
        let mut scene = catchbench_scene::load_scene(&path, &[]).unwrap();
        scene.cameras.a.drop_probability = Some(0.1);
        scene.barriers.late_edge_probability = Some(0.1);
        scene.barriers.late_edge_s = Some(1e-4);
        let events = FaultEvents {
            frames_lost: 2,
            late_edges: 1,
            light_step_s: None,
            frames_hidden: 0,
        };
        let caught = ThrowRecord {
            caught: true,
            fault_events: events,
            ..ThrowRecord::default()
        };
        let with = |mut r: ThrowRecord, events: FaultEvents| {
            r.fault_events = events;
            r
        };
        // Under `replan` each estimator has its own frames: record 3's ball was behind
        // its gripper, and nothing else happened in its frames.
        let hidden = FaultEvents {
            frames_hidden: 3,
            ..FaultEvents::default()
        };
        let mut records = vec![
            caught,
            with(missed(MissReason::PredictionError), events),
            with(missed(MissReason::OutOfReach), events),
            with(missed(MissReason::PredictionError), hidden),
            missed(MissReason::PredictionError),
        ];
        let mut calls = Vec::new();
        blame_fault_events(&scene, &mut records, |without, i| {
            let drops_off = without.cameras.a.drop_probability.is_none();
            let late_off = without.barriers.late_edge_probability.is_none();
            let gripper_off = !without.cameras.a.sees_gripper;
            if i == 3 {
                assert!(
                    gripper_off && !drops_off && !late_off,
                    "only the gripper off"
                );
                return Ok(true);
            }
            assert!(
                drops_off != late_off && !gripper_off,
                "one event off at a time"
            );
            calls.push((i, drops_off));
            // Record 1 is mended by the late edge's absence, record 2 by nothing.
            Ok::<bool, ()>(i == 1 && late_off)
        })
        .unwrap();
        // Record 4 had no event: never re-run.
        assert_eq!(calls, [(1, true), (1, false), (2, true), (2, false)]);
        assert_eq!(records[3].miss_reason, Some(MissReason::HiddenByGripper));
        assert_eq!(records[4].miss_reason, Some(MissReason::PredictionError));
        assert_eq!(records[1].miss_reason, Some(MissReason::LateBarrierEdge));
        let detail = records[1].miss_detail.as_deref().unwrap();
        assert!(detail.contains("late barrier edge") && detail.contains("prediction_error"));
        assert_eq!(records[2].miss_reason, Some(MissReason::OutOfReach));
        assert!(records[0].caught && records[0].miss_reason.is_none());
    }
}
