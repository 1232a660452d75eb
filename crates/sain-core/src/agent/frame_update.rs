//! Frame update: a new frame goes into every map and through candidate perception; every few
//! steps the graph and room maps are rebuilt, the current room is labelled from the view and
//! the target-relevant room R* is re-selected.

use std::collections::BTreeMap;

use sain_models::ops::{ImageTextScoreRequest, RoomLabelRequest, RoomRelevanceRequest};
use sain_models::{FrameRef, ModelSet, Operation, TargetFacts};
use sain_types::Observation;

use super::candidates::{CandidateTracker, PerceptionFrame, PerceptionReport};
use super::config::{AgentConfig, Policy};
use super::sain_agent::{AgentError, AgentMaps};
use super::trace::ModelFailure;
use crate::maps::{DepthFrame, MapError, RoomId, RoomLabel};

/// What the agent believes about the rooms: label votes per room and the rooms' relevance to
/// the target.
#[derive(Debug, Clone, Default)]
pub(super) struct RoomBeliefs {
    /// Per room: the summed label probabilities (in `room_names` order) and the views voted.
    pub votes: BTreeMap<RoomId, (Vec<f64>, u32)>,
    /// Relevance of each room name to the target, from the language model (recomputed when
    /// the facts change).
    pub relevance: Option<Vec<(String, f64)>>,
}

/// What a frame update works on: the maps, the candidates, the room beliefs and the count of
/// frames since the last refresh; the target facts it reads.
pub(super) struct FrameUpdater<'a> {
    /// The maps a frame goes into.
    pub maps: &'a mut AgentMaps,
    /// The object map and notes candidate perception updates.
    pub candidates: &'a mut CandidateTracker,
    /// Room label votes and relevance, updated at each refresh.
    pub rooms: &'a mut RoomBeliefs,
    /// Frames integrated since the graph and room maps were rebuilt.
    pub steps_since_refresh: &'a mut u32,
    /// The target facts (the category to detect, the verification's facts, room relevance).
    pub facts: &'a TargetFacts,
}

/// Integrates a new frame into every map and runs candidate perception.
///
/// The value map's image-text score and candidate perception (detection, segmentation,
/// verification) need nothing from each other. When the perception backend asks for it
/// ([`sain_models::Perception::scores_beside_detection`]: remote servers that can work at
/// the same time), the score is asked for on a thread of its own while candidate perception
/// runs, and the maps are integrated once both are done; otherwise the score comes first,
/// then the maps, then candidate perception. Either way the report lists the errors in the
/// same order (candidate perception's, then the score's).
pub(super) fn integrate_frame(
    ep: &mut FrameUpdater<'_>,
    config: &AgentConfig,
    models: &ModelSet,
    obs: &Observation,
) -> Result<PerceptionReport, AgentError> {
    let map_error = |source| AgentError::Map {
        step_index: obs.step_index,
        source,
    };
    let image = FrameRef::new(&obs.rgb, obs.frame_id);
    // The value map's score of this frame (FBE keeps no value map; a failed call writes none).
    let value_request = (config.policy != Policy::Fbe).then(|| {
        let category = ep.facts.category.as_deref().unwrap_or("object");
        ImageTextScoreRequest {
            text: config.perception.value_prompt.replace("{c}", category),
        }
    });
    let score = |request: &ImageTextScoreRequest| match models
        .perception
        .image_text_score(image, request)
    {
        Ok(s) => Ok(s.score.clamp(0.0, 1.0)),
        Err(e) => Err(ModelFailure::new(Operation::ImageTextScore, &e)),
    };
    let depth = DepthFrame {
        depth_m: &obs.depth_m,
        intrinsics: &obs.intrinsics,
        odom_from_camera: &obs.odom_from_camera,
        frame_id: obs.frame_id,
    };
    let frame = PerceptionFrame {
        rgb: &obs.rgb,
        depth_m: &obs.depth_m,
        intrinsics: &obs.intrinsics,
        odom_from_camera: &obs.odom_from_camera,
        frame_id: obs.frame_id,
        base_in_odom_m: obs.odom_pose.position_m,
    };
    let (mut report, value) =
        if value_request.is_some() && models.perception.scores_beside_detection() {
            let (candidates, facts) = (&mut *ep.candidates, ep.facts);
            let (report, value) = std::thread::scope(|scope| {
                let scored = value_request.as_ref().map(|request| {
                    std::thread::Builder::new()
                        .name("image-text score".into())
                        .spawn_scoped(scope, || score(request))
                        .map_err(|_| request)
                });
                let report =
                    candidates.process(&frame, models, config.policy, facts, &config.perception);
                let value = scored.map(|thread| match thread {
                    // A panic of the call goes on here, as it would have without the thread.
                    Ok(handle) => handle
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
                    // No thread could be started: the score is asked for here instead.
                    Err(request) => score(request),
                });
                (report, value)
            });
            integrate_maps(ep.maps, config, &depth, &value).map_err(map_error)?;
            (report, value)
        } else {
            let value = value_request.as_ref().map(score);
            integrate_maps(ep.maps, config, &depth, &value).map_err(map_error)?;
            let report =
                ep.candidates
                    .process(&frame, models, config.policy, ep.facts, &config.perception);
            (report, value)
        };
    if let Some(Err(error)) = value {
        report.errors.push(error);
    }
    *ep.steps_since_refresh += 1;
    if config.policy == Policy::Sain && *ep.steps_since_refresh >= config.maps.refresh_every_steps {
        refresh_structure(ep, config, models, obs, &mut report.errors).map_err(map_error)?;
    }
    Ok(report)
}

/// Integrates a depth frame into the maps, with the frame's value score when there is one.
fn integrate_maps(
    maps: &mut AgentMaps,
    config: &AgentConfig,
    depth: &DepthFrame<'_>,
    value: &Option<Result<f32, ModelFailure>>,
) -> Result<(), MapError> {
    let value_score = value.as_ref().and_then(|v| v.as_ref().ok().copied());
    maps.pipeline(&config.maps.graph)
        .integrate_frame(depth, value_score)?;
    Ok(())
}

/// Rebuilds the graph and room maps, labels the room the agent is in and re-selects R*.
fn refresh_structure(
    ep: &mut FrameUpdater<'_>,
    config: &AgentConfig,
    models: &ModelSet,
    obs: &Observation,
    errors: &mut Vec<ModelFailure>,
) -> Result<(), MapError> {
    *ep.steps_since_refresh = 0;
    if ep
        .maps
        .pipeline(&config.maps.graph)
        .refresh_structure()?
        .is_none()
    {
        return Ok(());
    }
    // Label the current room from this view (averaged over a few visits).
    let here = obs.odom_pose.position_m;
    if let Some(room) = ep.maps.rooms.room_at(here) {
        let votes = ep
            .rooms
            .votes
            .entry(room)
            .or_insert_with(|| (vec![0.0; config.perception.room_names.len()], 0));
        if votes.1 < 3 {
            match models.vlm.label_room(
                FrameRef::new(&obs.rgb, obs.frame_id),
                &RoomLabelRequest {
                    room_names: config.perception.room_names.clone(),
                },
            ) {
                Ok(l) => {
                    for (i, name) in config.perception.room_names.iter().enumerate() {
                        if let Some(v) = votes.0.get_mut(i) {
                            *v += l.probability_of(name) as f64;
                        }
                    }
                    votes.1 += 1;
                    let n = votes.1 as f64;
                    let probabilities: Vec<(String, f64)> = config
                        .perception
                        .room_names
                        .iter()
                        .cloned()
                        .zip(votes.0.iter().map(|v| v / n))
                        .collect();
                    if let Ok(label) = RoomLabel::new(probabilities) {
                        ep.maps.rooms.set_label(room, label)?;
                    }
                }
                Err(e) => errors.push(ModelFailure::new(Operation::LabelRoom, &e)),
            }
        }
    }
    // Room relevance from the target facts (recomputed when the facts change).
    if ep.rooms.relevance.is_none() {
        if let Some(category) = ep.facts.category.clone() {
            match models.language.room_relevance(&RoomRelevanceRequest {
                category,
                facts: ep.facts.clone(),
                room_names: config.perception.room_names.clone(),
            }) {
                Ok(r) => {
                    ep.rooms.relevance = Some(
                        r.scores
                            .into_iter()
                            .map(|s| (s.room, s.score as f64))
                            .collect(),
                    )
                }
                Err(e) => errors.push(ModelFailure::new(Operation::RoomRelevance, &e)),
            }
        }
    }
    if let Some(relevance) = &ep.rooms.relevance {
        ep.maps.rooms.select_target_room(|label| {
            relevance
                .iter()
                .map(|(room, score)| label.probability(room) * score)
                .sum()
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use sain_models::testing::{FakeModels, Unsupported};
    use sain_models::{BuiltinLanguage, Perception};

    use super::super::episode::Episode;
    use super::super::test_support::{blank_observation, language_only};
    use super::*;

    fn report_of(models: &ModelSet) -> Vec<ModelFailure> {
        let config = AgentConfig::default();
        let mut ep = Episode::new(&config, Some("chair".into())).unwrap();
        integrate_frame(
            &mut ep.frame_updater(),
            &config,
            models,
            &blank_observation(0),
        )
        .unwrap()
        .errors
    }

    #[test]
    fn a_score_asked_for_beside_detection_gives_the_report_of_one_asked_for_first() {
        let sequential = report_of(&language_only());
        let operations: Vec<String> = sequential.iter().map(|f| f.operation.to_string()).collect();
        assert_eq!(operations, ["detect", "image_text_score"], "{sequential:?}");
        assert!(sequential[0].to_string().starts_with("detect: "));
        // No vision, asking for the score beside detection; notes the threads of its calls.
        let score_threads = Arc::new(Mutex::new(Vec::new()));
        let noted = Arc::clone(&score_threads);
        let beside = FakeModels::new()
            .with_scores_beside_detection(true)
            .with_image_text_score(move |frame, request| {
                noted.lock().unwrap().push(std::thread::current().id());
                Unsupported.image_text_score(frame, request)
            });
        let models = ModelSet::new(
            Arc::new(beside),
            Arc::new(Unsupported),
            Arc::new(BuiltinLanguage::new()),
        );
        assert_eq!(report_of(&models), sequential);
        let threads = score_threads.lock().unwrap().clone();
        assert_eq!(threads.len(), 1);
        assert_ne!(
            threads[0],
            std::thread::current().id(),
            "on a thread of its own"
        );
    }
}
