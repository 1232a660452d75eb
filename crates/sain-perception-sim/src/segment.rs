//! Box-prompted segmentation from instance ids, with the errors of a real segmenter: boundary
//! erosion or dilation, bleeding into neighbours and background, holes (see
//! [`crate::config::SegmentationConfig`]). Occlusion is in the instance ids already.

use rand::Rng;
use sain_models::{BinaryMask, PixelBox};

use crate::config::SimPerceptionConfig;
use crate::frame_truth::AnalysedFrame;
use crate::seeding::{gaussian, stream, Stream};

/// The object id covering most of the box (at least `min_share` of it), if any.
pub fn box_object(frame: &AnalysedFrame, box_px: &PixelBox, min_share: f64) -> Option<u32> {
    let ids = &frame.truth.instance_ids;
    let b = box_px.clipped(ids.width_px(), ids.height_px());
    let counts = frame.ids_where_within(&b, |u, v| inside_box(&b, u, v));
    let area: usize = counts.iter().map(|c| c.1).sum();
    counts
        .iter()
        .find(|(id, n)| *id != 0 && *n as f64 >= min_share * area as f64)
        .map(|c| c.0)
}

fn inside_box(b: &PixelBox, u: u32, v: u32) -> bool {
    let (cu, cv) = (u as f32 + 0.5, v as f32 + 0.5);
    cu >= b.u_min_px && cu < b.u_max_px && cv >= b.v_min_px && cv < b.v_max_px
}

/// The exact mask: the pixels inside the box of the object covering most of it, or the box
/// itself when no object covers enough of it (a segmenter's failure mode).
pub fn exact_mask(frame: &AnalysedFrame, box_px: &PixelBox, min_share: f64) -> BinaryMask {
    let ids = &frame.truth.instance_ids;
    let (w, h) = (ids.width_px(), ids.height_px());
    let b = box_px.clipped(w, h);
    match box_object(frame, &b, min_share) {
        Some(id) => BinaryMask::from_fn(w, h, |u, v| {
            inside_box(&b, u, v) && ids.get(u, v) == Some(id)
        }),
        None => BinaryMask::from_box(w, h, &b),
    }
}

/// A local window of the image, the only part a mask edit touches.
struct Window {
    u0: u32,
    v0: u32,
    w: u32,
    h: u32,
    bits: Vec<bool>,
}

impl Window {
    fn get(&self, u: i64, v: i64) -> bool {
        if u < 0 || v < 0 || u >= i64::from(self.w) || v >= i64::from(self.h) {
            return false;
        }
        self.bits
            .get(v as usize * self.w as usize + u as usize)
            .copied()
            .unwrap_or(false)
    }

    fn count(&self) -> usize {
        self.bits.iter().filter(|b| **b).count()
    }

    /// One step of 4-neighbour dilation (`grow`) or erosion.
    fn morph(&mut self, grow: bool) {
        let mut next = self.bits.clone();
        for v in 0..i64::from(self.h) {
            for u in 0..i64::from(self.w) {
                let here = self.get(u, v);
                let n = [(u - 1, v), (u + 1, v), (u, v - 1), (u, v + 1)];
                let idx = v as usize * self.w as usize + u as usize;
                if grow && !here && n.iter().any(|&(a, b)| self.get(a, b)) {
                    if let Some(x) = next.get_mut(idx) {
                        *x = true;
                    }
                }
                if !grow && here && n.iter().any(|&(a, b)| !self.get(a, b)) {
                    if let Some(x) = next.get_mut(idx) {
                        *x = false;
                    }
                }
            }
        }
        self.bits = next;
    }
}

/// Box-prompted segmentation with the configured errors, seeded by frame and box.
pub fn segment(
    frame: &AnalysedFrame,
    config: &SimPerceptionConfig,
    box_px: &PixelBox,
) -> BinaryMask {
    let s = &config.segmentation;
    let ids = &frame.truth.instance_ids;
    let (w, h) = (ids.width_px(), ids.height_px());
    let b = box_px.clipped(w, h);
    let exact = exact_mask(frame, &b, s.min_object_share);
    let Some(object_id) = box_object(frame, &b, s.min_object_share) else {
        return exact;
    };
    let key = [b.u_min_px, b.v_min_px, b.u_max_px, b.v_max_px]
        .iter()
        .fold(0u64, |k, x| {
            k.rotate_left(13) ^ u64::from((x.max(0.0) * 4.0) as u32)
        });
    let mut rng = stream(
        config.seed,
        frame.truth.frame_id,
        Stream::Segment,
        u64::from(object_id),
        key,
    );
    let size_scale = (w as f64 * h as f64 / crate::frame_truth::REFERENCE_PIXELS).sqrt();
    let side_px = f64::from(b.width_px().min(b.height_px())).max(1.0);
    let radius =
        s.boundary_sd_px * gaussian(&mut rng) * (side_px / s.reference_box_px).clamp(0.5, 1.5);
    // Stochastic rounding keeps sub-pixel errors of small boxes on average.
    let steps = (radius.abs() + rng.random::<f64>()).floor() as i64 * radius.signum() as i64;
    let band = (s.bleed_band_px * size_scale).round().max(0.0) as u32;
    let margin = steps.unsigned_abs() as u32 + band + 1;
    let u0 = (b.u_min_px.floor() as u32).saturating_sub(margin);
    let v0 = (b.v_min_px.floor() as u32).saturating_sub(margin);
    let u1 = ((b.u_max_px.ceil() as u32) + margin).min(w);
    let v1 = ((b.v_max_px.ceil() as u32) + margin).min(h);
    let mut win = Window {
        u0,
        v0,
        w: u1.saturating_sub(u0),
        h: v1.saturating_sub(v0),
        bits: Vec::new(),
    };
    win.bits = (0..win.h)
        .flat_map(|dv| (0..win.w).map(move |du| (du, dv)))
        .map(|(du, dv)| exact.get(u0 + du, v0 + dv))
        .collect();
    let original = win.count();
    // Boundary error: erode or dilate, never to (almost) nothing.
    let before = win.bits.clone();
    for _ in 0..steps.unsigned_abs() {
        win.morph(steps > 0);
    }
    if win.count() * 4 < original {
        win.bits = before;
    }
    let depth = &frame.truth.depth_m;
    let object_depth_m = frame
        .views
        .iter()
        .find(|v| v.id.0 == object_id)
        .map_or(0.0, |v| v.distance_m);
    // Bleeding: a band on one side takes the pixels at a similar depth (a touching neighbour,
    // the floor under it, the wall behind it).
    if band > 0 && rng.random::<f64>() < s.bleed_rate {
        let side = rng.random_range(0..4u32);
        let (bu0, bv0) = (b.u_min_px.max(0.0) as u32, b.v_min_px.max(0.0) as u32);
        let (bu1, bv1) = (b.u_max_px.max(0.0) as u32, b.v_max_px.max(0.0) as u32);
        let (ru, rv) = match side {
            0 => (bu0.saturating_sub(band)..bu0, bv0..bv1),
            1 => (bu1..(bu1 + band).min(w), bv0..bv1),
            2 => (bu0..bu1, bv0.saturating_sub(band)..bv0),
            _ => (bu0..bu1, bv1..(bv1 + band).min(h)),
        };
        for v in rv {
            for u in ru.clone() {
                let close = depth
                    .get_m(u, v)
                    .is_some_and(|d| (f64::from(d) - object_depth_m).abs() <= s.bleed_depth_m);
                if close {
                    let (du, dv) = (u.saturating_sub(win.u0), v.saturating_sub(win.v0));
                    if du < win.w && dv < win.h {
                        if let Some(x) = win.bits.get_mut((dv * win.w + du) as usize) {
                            *x = true;
                        }
                    }
                }
            }
        }
    }
    // Holes: thin parts, specular surfaces and low contrast leave gaps.
    for _ in 0..s.max_holes {
        if rng.random::<f64>() >= s.hole_rate {
            continue;
        }
        let cu = f64::from(b.u_min_px) + rng.random::<f64>() * f64::from(b.width_px());
        let cv = f64::from(b.v_min_px) + rng.random::<f64>() * f64::from(b.height_px());
        let r = side_px * s.hole_max_frac * (0.3 + 0.7 * rng.random::<f64>());
        for dv in 0..win.h {
            for du in 0..win.w {
                let (u, v) = (f64::from(win.u0 + du) + 0.5, f64::from(win.v0 + dv) + 0.5);
                if (u - cu).powi(2) + (v - cv).powi(2) <= r * r {
                    if let Some(x) = win.bits.get_mut((dv * win.w + du) as usize) {
                        *x = false;
                    }
                }
            }
        }
    }
    if win.count() == 0 {
        return exact;
    }
    BinaryMask::from_fn(w, h, |u, v| {
        u >= win.u0 && v >= win.v0 && win.get(i64::from(u - win.u0), i64::from(v - win.v0))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_truth::analyse;
    use crate::frame_truth::tests::{scene, small_camera, truth_at};
    use sain_sim::ObjectId;

    #[test]
    fn exact_mask_returns_the_object_pixels_and_box_fallback() {
        let house = scene();
        let f = analyse(
            truth_at(&house, 0.5, 0.0, 1),
            &house,
            &small_camera(),
            &SimPerceptionConfig::default().visibility,
        );
        let view = f.view(ObjectId(1)).unwrap();
        let mask = exact_mask(&f, &view.box_px, 0.1);
        assert_eq!(mask.area_px(), view.visible_px);
        let empty = exact_mask(&f, &PixelBox::new(0.0, 0.0, 5.0, 5.0), 0.1);
        assert_eq!(empty.area_px(), 25);
    }

    #[test]
    fn noisy_masks_differ_from_the_instance_mask_but_stay_close() {
        let house = scene();
        let cfg = SimPerceptionConfig::default();
        let mut ious = Vec::new();
        for k in 0..60u64 {
            let x = 0.3 + (k % 6) as f64 * 0.2;
            let f = analyse(
                truth_at(&house, x, 0.0, k),
                &house,
                &small_camera(),
                &cfg.visibility,
            );
            let view = f.view(ObjectId(1)).unwrap();
            let exact = exact_mask(&f, &view.box_px, 0.1);
            let noisy = segment(&f, &cfg, &view.box_px);
            ious.push(f64::from(noisy.iou(&exact)));
            assert_eq!(segment(&f, &cfg, &view.box_px), noisy, "seeded");
        }
        ious.sort_by(f64::total_cmp);
        let median = ious[ious.len() / 2];
        let imperfect = ious.iter().filter(|i| **i < 0.999).count();
        assert!(
            imperfect > ious.len() / 2,
            "most masks are imperfect: {ious:?}"
        );
        assert!(median > 0.6 && median < 0.98, "median IoU {median}");
        assert!(ious[0] > 0.2, "no mask is lost entirely: {ious:?}");
        let clean = SimPerceptionConfig::oracle_like();
        let f = analyse(
            truth_at(&house, 0.5, 0.0, 1),
            &house,
            &small_camera(),
            &clean.visibility,
        );
        let view = f.view(ObjectId(1)).unwrap();
        assert_eq!(
            segment(&f, &clean, &view.box_px),
            exact_mask(&f, &view.box_px, 0.1)
        );
    }
}
