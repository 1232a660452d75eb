//! The step trace folder: an index of JSON lines and a file of compressed arrays.
//!
//! `DIR/timeline.jsonl`: the first line is `{"format": "sain-timeline", "version": 1,
//! "title": ...}`; every other line is one item: `{"step": {"agent_step", "counted_step"} or
//! null (static), "entity", "kind", ...}` with the item's small parts inline and its arrays
//! as `"arrays": {name: {"offset", "bytes", "dtype", "shape"}}`, each a zlib stream at that
//! byte offset of `DIR/timeline.bin` (C order, little-endian; dtypes `u8`, `u16`, `f32`).
//!
//! Kinds: `image` (array `rgb`, `u8` `[h, w, 3]`), `depth` (array `depth_mm`, `u16`
//! `[h, w]`, millimetres, 0 where there is no reading), `boxes`, `class_grid` (array
//! `classes`, `u16`), `field_grid` (array `values`, `f32`, NaN where there is none; `range`),
//! `points` (arrays `positions_px` `f32` `[n, 2]` and `colours` `u8` `[n, 3]`; `labels`),
//! `strips`, `scalar`, `text`, `document`, `classes`, `clear`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use flate2::write::ZlibEncoder;
use flate2::Compression;
use serde_json::{json, Map, Value};

use super::{check_item, TimelineError, TimelineItem, TimelineSink, TimelineStep};

/// The index's `format`.
pub const FORMAT_NAME: &str = "sain-timeline";
/// The index's `version`.
pub const FORMAT_VERSION: u32 = 1;
/// File name of the index.
pub const INDEX_FILE: &str = "timeline.jsonl";
/// File name of the arrays.
pub const ARRAYS_FILE: &str = "timeline.bin";

/// Writes a step trace folder (see the module docs).
pub struct TimelineWriter {
    dir: PathBuf,
    index: BufWriter<File>,
    arrays: BufWriter<File>,
    arrays_offset: u64,
    step: Option<TimelineStep>,
    items: u64,
}

impl TimelineWriter {
    /// Creates `dir` (and its parents) and starts the index with `title`. Files of an earlier
    /// timeline in `dir` are replaced.
    pub fn create(dir: &Path, title: &str) -> Result<Self, TimelineError> {
        std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        let open = |name: &str| {
            let path = dir.join(name);
            File::create(&path)
                .map(BufWriter::new)
                .map_err(|e| io_error(&path, e))
        };
        let mut writer = Self {
            dir: dir.to_path_buf(),
            index: open(INDEX_FILE)?,
            arrays: open(ARRAYS_FILE)?,
            arrays_offset: 0,
            step: None,
            items: 0,
        };
        let header = json!({"format": FORMAT_NAME, "version": FORMAT_VERSION, "title": title});
        writer.write_line(&header)?;
        Ok(writer)
    }

    /// The folder written to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Items written so far.
    pub fn item_count(&self) -> u64 {
        self.items
    }

    /// Flushes both files; returns the number of items written.
    pub fn finish(mut self) -> Result<u64, TimelineError> {
        self.flush()?;
        Ok(self.items)
    }

    fn flush(&mut self) -> Result<(), TimelineError> {
        let (index, arrays) = (self.dir.join(INDEX_FILE), self.dir.join(ARRAYS_FILE));
        self.arrays.flush().map_err(|e| io_error(&arrays, e))?;
        self.index.flush().map_err(|e| io_error(&index, e))
    }

    fn write_line(&mut self, line: &Value) -> Result<(), TimelineError> {
        let path = self.dir.join(INDEX_FILE);
        let text = serde_json::to_string(line).map_err(|e| TimelineError::Invalid {
            entity: "index".to_string(),
            reason: e.to_string(),
        })?;
        writeln!(self.index, "{text}").map_err(|e| io_error(&path, e))
    }

    /// Appends one compressed array; returns its description for the index.
    fn write_array(
        &mut self,
        bytes: &[u8],
        dtype: &str,
        shape: &[usize],
    ) -> Result<Value, TimelineError> {
        let path = self.dir.join(ARRAYS_FILE);
        let mut encoder = ZlibEncoder::new(Vec::new(), Compression::fast());
        encoder.write_all(bytes).map_err(|e| io_error(&path, e))?;
        let compressed = encoder.finish().map_err(|e| io_error(&path, e))?;
        self.arrays
            .write_all(&compressed)
            .map_err(|e| io_error(&path, e))?;
        let offset = self.arrays_offset;
        self.arrays_offset += compressed.len() as u64;
        Ok(json!({"offset": offset, "bytes": compressed.len(), "dtype": dtype, "shape": shape}))
    }
}

impl TimelineSink for TimelineWriter {
    fn set_step(&mut self, step: TimelineStep) {
        if self.step.is_some() {
            // Each finished step is on disk: a run that dies keeps its timeline so far. A
            // failed flush shows again at the next write.
            let _ = self.flush();
        }
        self.step = Some(step);
    }

    fn log(&mut self, entity: &str, item: TimelineItem) -> Result<(), TimelineError> {
        check_item(entity, &item)?;
        let mut line = Map::new();
        line.insert("step".into(), json!(self.step));
        line.insert("entity".into(), json!(entity));
        let mut arrays = Map::new();
        let kind = match item {
            TimelineItem::Image(rgb) => {
                let shape = [rgb.height_px() as usize, rgb.width_px() as usize, 3];
                arrays.insert("rgb".into(), self.write_array(rgb.as_raw(), "u8", &shape)?);
                "image"
            }
            TimelineItem::Depth(depth) => {
                let shape = [depth.height_px() as usize, depth.width_px() as usize];
                let mm: Vec<u8> = depth
                    .as_raw_m()
                    .iter()
                    .flat_map(|&d| depth_mm(d).to_le_bytes())
                    .collect();
                arrays.insert("depth_mm".into(), self.write_array(&mm, "u16", &shape)?);
                "depth"
            }
            TimelineItem::Boxes {
                boxes_px,
                labels,
                colours,
            } => {
                line.insert("boxes_px".into(), json!(boxes_px));
                line.insert("labels".into(), json!(labels));
                line.insert("colours".into(), json!(colours));
                "boxes"
            }
            TimelineItem::ClassGrid { window, classes } => {
                let bytes: Vec<u8> = classes.iter().flat_map(|c| c.to_le_bytes()).collect();
                let shape = [window.height() as usize, window.width() as usize];
                line.insert("window".into(), json!(window));
                arrays.insert("classes".into(), self.write_array(&bytes, "u16", &shape)?);
                "class_grid"
            }
            TimelineItem::FieldGrid {
                window,
                values,
                range,
            } => {
                let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
                let shape = [window.height() as usize, window.width() as usize];
                line.insert("window".into(), json!(window));
                line.insert("range".into(), json!(range));
                arrays.insert("values".into(), self.write_array(&bytes, "f32", &shape)?);
                "field_grid"
            }
            TimelineItem::Points {
                positions_px,
                colours,
                labels,
                radius_px,
            } => {
                let n = positions_px.len();
                let xy: Vec<u8> = positions_px
                    .iter()
                    .flatten()
                    .flat_map(|v| v.to_le_bytes())
                    .collect();
                let rgb: Vec<u8> = colours.iter().flatten().copied().collect();
                arrays.insert(
                    "positions_px".into(),
                    self.write_array(&xy, "f32", &[n, 2])?,
                );
                arrays.insert("colours".into(), self.write_array(&rgb, "u8", &[n, 3])?);
                line.insert("labels".into(), json!(labels));
                line.insert("radius_px".into(), json!(radius_px));
                "points"
            }
            TimelineItem::Strips {
                strips,
                colours,
                labels,
                radius_px,
            } => {
                line.insert("strips".into(), json!(strips));
                line.insert("colours".into(), json!(colours));
                line.insert("labels".into(), json!(labels));
                line.insert("radius_px".into(), json!(radius_px));
                "strips"
            }
            TimelineItem::Scalar(value) => {
                line.insert("value".into(), json!(value));
                "scalar"
            }
            TimelineItem::Text(text) => {
                line.insert("text".into(), json!(text));
                "text"
            }
            TimelineItem::Document(text) => {
                line.insert("text".into(), json!(text));
                "document"
            }
            TimelineItem::Classes(classes) => {
                let list: Vec<Value> = classes
                    .iter()
                    .map(|(id, name, colour)| json!({"id": id, "name": name, "colour": colour}))
                    .collect();
                line.insert("classes".into(), Value::Array(list));
                "classes"
            }
            TimelineItem::Clear => "clear",
        };
        line.insert("kind".into(), json!(kind));
        if !arrays.is_empty() {
            line.insert("arrays".into(), Value::Object(arrays));
        }
        self.write_line(&Value::Object(line))?;
        self.items += 1;
        Ok(())
    }
}

/// A depth reading in whole millimetres (0: no reading; at most 65,535).
fn depth_mm(depth_m: f32) -> u16 {
    if depth_m.is_finite() && depth_m > 0.0 {
        (depth_m * 1000.0).round().min(f32::from(u16::MAX)) as u16
    } else {
        0
    }
}

fn io_error(path: &Path, source: std::io::Error) -> TimelineError {
    TimelineError::Io {
        path: path.display().to_string(),
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::timeline::GridWindow;
    use flate2::read::ZlibDecoder;
    use std::io::Read;

    fn array(dir: &Path, spec: &Value) -> Vec<u8> {
        let all = std::fs::read(dir.join(ARRAYS_FILE)).unwrap();
        let (offset, bytes) = (
            spec["offset"].as_u64().unwrap() as usize,
            spec["bytes"].as_u64().unwrap() as usize,
        );
        let mut out = Vec::new();
        ZlibDecoder::new(&all[offset..offset + bytes])
            .read_to_end(&mut out)
            .unwrap();
        out
    }

    #[test]
    fn items_are_written_as_index_lines_and_compressed_arrays() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = TimelineWriter::create(dir.path(), "test").unwrap();
        w.log(
            "map/obstacles",
            TimelineItem::Classes(vec![(1, "free".into(), [1, 2, 3])]),
        )
        .unwrap();
        w.set_step(TimelineStep {
            agent_step: 0,
            counted_step: 0,
        });
        let window = GridWindow {
            x0: 3,
            y0: 4,
            x1: 6,
            y1: 6,
            grid_height: 10,
        };
        w.log(
            "map/value",
            TimelineItem::FieldGrid {
                window,
                values: vec![0.0, 0.5, 1.0, f32::NAN, 0.25, 0.75],
                range: [0.0, 1.0],
            },
        )
        .unwrap();
        let depth = sain_types::DepthImage::from_raw(2, 1, vec![1.2345, f32::NAN]).unwrap();
        w.log("camera/depth", TimelineItem::Depth(depth)).unwrap();
        assert_eq!(w.finish().unwrap(), 3);

        let text = std::fs::read_to_string(dir.path().join(INDEX_FILE)).unwrap();
        let lines: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0]["format"], FORMAT_NAME);
        assert_eq!(lines[1]["step"], Value::Null);
        assert_eq!(lines[1]["classes"][0]["name"], "free");
        assert_eq!(lines[2]["kind"], "field_grid");
        assert_eq!(lines[2]["step"]["agent_step"], 0);
        assert_eq!(lines[2]["window"]["x1"], 6);
        let spec = &lines[2]["arrays"]["values"];
        assert_eq!(spec["shape"], json!([2, 3]));
        let values: Vec<f32> = array(dir.path(), spec)
            .chunks(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        assert_eq!(values[..3], [0.0, 0.5, 1.0]);
        assert!(values[3].is_nan());
        let mm = array(dir.path(), &lines[3]["arrays"]["depth_mm"]);
        assert_eq!(mm, [0xd3, 0x04, 0, 0], "1.2345 m is 1235 mm, NaN is 0");
    }

    #[test]
    fn a_grid_of_the_wrong_size_is_refused_with_its_entity() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = TimelineWriter::create(dir.path(), "test").unwrap();
        let window = GridWindow {
            x0: 0,
            y0: 0,
            x1: 2,
            y1: 2,
            grid_height: 2,
        };
        let err = w
            .log(
                "map/rooms",
                TimelineItem::ClassGrid {
                    window,
                    classes: vec![1, 2, 3],
                },
            )
            .unwrap_err()
            .to_string();
        assert!(err.contains("map/rooms") && err.contains("2x2"), "{err}");
    }

    #[test]
    fn an_unwritable_folder_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a_file");
        std::fs::write(&file, "x").unwrap();
        let err = TimelineWriter::create(&file.join("sub"), "t")
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("a_file"), "{err}");
    }
}
