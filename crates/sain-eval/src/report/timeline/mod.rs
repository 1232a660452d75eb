//! A step timeline of an episode: every layer the agent had at every step, for viewers such
//! as rerun.
//!
//! The agent's state after each step ([`crate::run::agent_run::StepView`]) is turned into
//! entities ([`StepRecorder`]): the RGB and depth frames, the detector's boxes with their gate
//! entropy, the obstacle, value, room, graph and object maps, the frontiers with their score
//! `s` and its four factors, the route and history corridors with `M_route` and `H_t`, the
//! trajectory, and each question with its answer and what it changed. They go to a
//! [`TimelineSink`]: [`MemorySink`] keeps them (tests), [`TimelineWriter`] writes the step
//! trace folder that the Python package turns into a rerun recording
//! (`python -m sain_nav.timeline DIR -o episode.rrd`).
//!
//! Map entities share one 2-D space, *map pixels* of the agent's obstacle grid: `x` is the
//! cell column, `y` grows downwards from the grid's top row (odometry `y` up is image `y`
//! down), one unit per cell. Grids are windows of that grid ([`GridWindow`]).

mod recorder;
mod writer;

pub use recorder::{StepRecorder, ENTITIES};
pub use writer::{TimelineWriter, ARRAYS_FILE, FORMAT_NAME, FORMAT_VERSION, INDEX_FILE};

use sain_draw::Rgb;
use sain_types::{DepthImage, RgbImage};
use serde::Serialize;

/// Where a step lies on the timeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct TimelineStep {
    /// Agent steps so far (every action, questions included), from 0.
    pub agent_step: u32,
    /// Counted steps (moves, turns and stop) before this one.
    pub counted_step: u32,
}

/// A window of the obstacle grid: cells `x0..x1` by `y0..y1` (odometry `y` up), stored
/// row-major from the top row (`y1 - 1`) down, as an image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct GridWindow {
    /// First column.
    pub x0: u32,
    /// First row (bottom).
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row (top).
    pub y1: u32,
    /// Rows of the whole grid (to place the window in map pixels: its top-left corner is
    /// at `(x0, grid_height - y1)`).
    pub grid_height: u32,
}

impl GridWindow {
    /// Width, cells.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Height, cells.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.width() as usize * self.height() as usize
    }
}

/// One thing logged on the timeline.
#[derive(Debug, Clone, PartialEq)]
pub enum TimelineItem {
    /// A colour image (the camera's view).
    Image(RgbImage),
    /// A depth image, metres.
    Depth(DepthImage),
    /// Boxes on the camera image, pixels `[u_min, v_min, u_max, v_max]`.
    Boxes {
        /// The boxes.
        boxes_px: Vec<[f32; 4]>,
        /// A label per box.
        labels: Vec<String>,
        /// A colour per box.
        colours: Vec<Rgb>,
    },
    /// A grid of class ids (see [`TimelineItem::Classes`]), row-major from the top row.
    ClassGrid {
        /// Where the grid lies.
        window: GridWindow,
        /// One class id per cell.
        classes: Vec<u16>,
    },
    /// A grid of real values (`NaN`: no value), row-major from the top row.
    FieldGrid {
        /// Where the grid lies.
        window: GridWindow,
        /// One value per cell.
        values: Vec<f32>,
        /// The range the values are shown over (`[low, high]`).
        range: [f32; 2],
    },
    /// Points in map pixels.
    Points {
        /// Positions, map pixels.
        positions_px: Vec<[f32; 2]>,
        /// A colour per point.
        colours: Vec<Rgb>,
        /// A label per point (may be empty).
        labels: Vec<String>,
        /// Radius, map pixels.
        radius_px: f32,
    },
    /// Polylines in map pixels.
    Strips {
        /// The polylines.
        strips: Vec<Vec<[f32; 2]>>,
        /// A colour per polyline.
        colours: Vec<Rgb>,
        /// A label per polyline (may be empty).
        labels: Vec<String>,
        /// Line radius, map pixels.
        radius_px: f32,
    },
    /// One value of a time series.
    Scalar(f64),
    /// A line of a text log.
    Text(String),
    /// A markdown document (replaces the previous one).
    Document(String),
    /// The names and colours of the class ids of an entity's [`TimelineItem::ClassGrid`]s.
    Classes(Vec<(u16, String, Rgb)>),
    /// Clears the entity (nothing of it is shown from this step on).
    Clear,
}

/// Errors of the timeline.
#[derive(Debug, thiserror::Error)]
pub enum TimelineError {
    /// Writing the step trace folder failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// An item does not fit its description (e.g. a grid of the wrong size).
    #[error("{entity}: {reason}")]
    Invalid {
        /// The entity.
        entity: String,
        /// Why.
        reason: String,
    },
}

/// Where the timeline goes.
pub trait TimelineSink {
    /// Items logged from now on belong to `step`; before the first call they are static
    /// (true at every step).
    fn set_step(&mut self, step: TimelineStep);
    /// Logs `item` under `entity` (a `/`-separated path, e.g. `map/frontiers`).
    fn log(&mut self, entity: &str, item: TimelineItem) -> Result<(), TimelineError>;
}

/// One logged item, as [`MemorySink`] keeps it.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedItem {
    /// The step (`None`: static).
    pub step: Option<TimelineStep>,
    /// The entity path.
    pub entity: String,
    /// The item.
    pub item: TimelineItem,
}

/// A sink that keeps every item in memory.
#[derive(Debug, Default, Clone)]
pub struct MemorySink {
    step: Option<TimelineStep>,
    /// Everything logged, in order.
    pub items: Vec<LoggedItem>,
}

impl MemorySink {
    /// An empty sink.
    pub fn new() -> Self {
        Self::default()
    }

    /// The items logged under `entity`, in order.
    pub fn of(&self, entity: &str) -> impl Iterator<Item = &LoggedItem> {
        let entity = entity.to_string();
        self.items.iter().filter(move |i| i.entity == entity)
    }
}

impl TimelineSink for MemorySink {
    fn set_step(&mut self, step: TimelineStep) {
        self.step = Some(step);
    }

    fn log(&mut self, entity: &str, item: TimelineItem) -> Result<(), TimelineError> {
        check_item(entity, &item)?;
        self.items.push(LoggedItem {
            step: self.step,
            entity: entity.to_string(),
            item,
        });
        Ok(())
    }
}

/// Checks that an item's parts agree in size (a grid has one value per cell, a label list is
/// empty or one per element).
pub fn check_item(entity: &str, item: &TimelineItem) -> Result<(), TimelineError> {
    let bad = |reason: String| {
        Err(TimelineError::Invalid {
            entity: entity.to_string(),
            reason,
        })
    };
    let per_element = |what: &str, n: usize, labels: usize, colours: usize| {
        if colours != n || (labels != 0 && labels != n) {
            bad(format!(
                "{n} {what} with {colours} colours and {labels} labels"
            ))
        } else {
            Ok(())
        }
    };
    match item {
        TimelineItem::ClassGrid { window, classes } if classes.len() != window.cell_count() => {
            bad(format!(
                "{} class ids for a {}x{} window",
                classes.len(),
                window.width(),
                window.height()
            ))
        }
        TimelineItem::FieldGrid { window, values, .. } if values.len() != window.cell_count() => {
            bad(format!(
                "{} values for a {}x{} window",
                values.len(),
                window.width(),
                window.height()
            ))
        }
        TimelineItem::Boxes {
            boxes_px,
            labels,
            colours,
        } => per_element("boxes", boxes_px.len(), labels.len(), colours.len()),
        TimelineItem::Points {
            positions_px,
            labels,
            colours,
            ..
        } => per_element("points", positions_px.len(), labels.len(), colours.len()),
        TimelineItem::Strips {
            strips,
            labels,
            colours,
            ..
        } => per_element("strips", strips.len(), labels.len(), colours.len()),
        _ => Ok(()),
    }
}

/// A step trace folder written during a run: a [`StepRecorder`] on a [`TimelineWriter`].
pub struct EpisodeTimeline {
    writer: TimelineWriter,
    recorder: StepRecorder,
}

impl EpisodeTimeline {
    /// Starts the folder `dir` (see [`TimelineWriter::create`]).
    pub fn create(dir: &std::path::Path, title: &str) -> Result<Self, TimelineError> {
        Ok(Self {
            writer: TimelineWriter::create(dir, title)?,
            recorder: StepRecorder::new(),
        })
    }

    /// Records one step.
    pub fn add_step(
        &mut self,
        view: &crate::run::agent_run::StepView,
    ) -> Result<(), TimelineError> {
        self.recorder.record(&mut self.writer, view)
    }

    /// Finishes the folder: the steps and the items written.
    pub fn finish(self) -> Result<(u32, u64), TimelineError> {
        let steps = self.recorder.steps();
        Ok((steps, self.writer.finish()?))
    }
}
