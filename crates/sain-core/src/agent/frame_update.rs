//! Frame update: a new frame goes into every map and through candidate perception; every few
//! steps the graph and room maps are rebuilt, the current room is labelled from the view and
//! the target-relevant room R* is re-selected.

use std::collections::BTreeMap;

use sain_models::ops::{ImageTextScoreRequest, RoomLabelRequest, RoomRelevanceRequest};
use sain_models::{FrameRef, ModelSet};
use sain_types::Observation;

use super::candidates::{PerceptionFrame, PerceptionReport};
use super::config::{AgentConfig, Policy};
use super::episode::Episode;
use super::sain_agent::AgentError;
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

/// Integrates a new frame into every map and runs candidate perception.
pub(super) fn integrate_frame(
    ep: &mut Episode,
    config: &AgentConfig,
    models: &ModelSet,
    obs: &Observation,
) -> Result<PerceptionReport, AgentError> {
    let map_error = |source| AgentError::Map {
        step_index: obs.step_index,
        source,
    };
    let image = FrameRef::new(&obs.rgb, obs.frame_id);
    let mut errors = Vec::new();
    // The value map's score of this frame (FBE keeps no value map; a failed call writes none).
    let value_score = if config.policy == Policy::Fbe {
        None
    } else {
        let category = ep.dialogue.facts.category.as_deref().unwrap_or("object");
        let text = config.perception.value_prompt.replace("{c}", category);
        match models
            .perception
            .image_text_score(image, &ImageTextScoreRequest { text })
        {
            Ok(s) => Some(s.score.clamp(0.0, 1.0)),
            Err(e) => {
                errors.push(format!("image_text_score: {e}"));
                None
            }
        }
    };
    let frame = DepthFrame {
        depth_m: &obs.depth_m,
        intrinsics: &obs.intrinsics,
        odom_from_camera: &obs.odom_from_camera,
        frame_id: obs.frame_id,
    };
    ep.maps
        .pipeline(&config.maps.graph)
        .integrate_frame(&frame, value_score)
        .map_err(map_error)?;
    let frame = PerceptionFrame {
        rgb: &obs.rgb,
        depth_m: &obs.depth_m,
        intrinsics: &obs.intrinsics,
        odom_from_camera: &obs.odom_from_camera,
        frame_id: obs.frame_id,
        base_in_odom_m: obs.odom_pose.position_m,
    };
    let mut report = ep.candidates.process(
        &frame,
        models,
        config.policy,
        &ep.dialogue.facts,
        &config.perception,
    );
    report.errors.extend(errors);
    ep.steps_since_refresh += 1;
    if config.policy == Policy::Sain && ep.steps_since_refresh >= config.maps.refresh_every_steps {
        refresh_structure(ep, config, models, obs, &mut report.errors).map_err(map_error)?;
    }
    Ok(report)
}

/// Rebuilds the graph and room maps, labels the room the agent is in and re-selects R*.
fn refresh_structure(
    ep: &mut Episode,
    config: &AgentConfig,
    models: &ModelSet,
    obs: &Observation,
    errors: &mut Vec<String>,
) -> Result<(), MapError> {
    ep.steps_since_refresh = 0;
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
                Err(e) => errors.push(format!("label_room: {e}")),
            }
        }
    }
    // Room relevance from the target facts (recomputed when the facts change).
    if ep.rooms.relevance.is_none() {
        if let Some(category) = ep.dialogue.facts.category.clone() {
            match models.language.room_relevance(&RoomRelevanceRequest {
                category,
                facts: ep.dialogue.facts.clone(),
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
                Err(e) => errors.push(format!("room_relevance: {e}")),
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
