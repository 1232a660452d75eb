//! Episode files: JSON Lines, one [`Episode`] per line, gzip-compressed when the file starts
//! with the gzip magic bytes (or, when writing, when the name ends in `.gz`).

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use thiserror::Error;

use super::{Episode, EPISODE_SCHEMA_VERSION};

/// An error reading or writing an episode file; always names the file, and the line and field
/// where that applies.
#[derive(Debug, Error)]
pub enum EpisodeFileError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A line is not valid JSON or does not match the schema.
    #[error("{path}:{line}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Path of the offending field (`.` for the whole record).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The file holds no episode.
    #[error("{path}: the file holds no episode")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A line is longer than [`MAX_EPISODE_LINE_BYTES`] (not an episode file, or a runaway
    /// field); reading stops there instead of growing without bound.
    #[error("{path}:{line}: the line is longer than {max_bytes} bytes (MAX_EPISODE_LINE_BYTES); not an episode record")]
    LineTooLong {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The bound.
        max_bytes: usize,
    },
}

/// The longest line an episode file may hold, bytes (a generated episode takes about 1 KB).
pub const MAX_EPISODE_LINE_BYTES: usize = 1 << 20;

/// The longest instruction an episode may give, characters (the benchmark's are one short
/// sentence; a long one would slow every model call of the episode).
pub const MAX_INSTRUCTION_CHARS: usize = 1000;

/// The UTF-8 byte-order mark, accepted (and skipped) at the start of a file.
const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// One line read by [`read_bounded_line`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundedLine {
    /// The input has ended (nothing was read).
    End,
    /// A line was read into the buffer (without its `\n`); `terminated` tells whether it
    /// ended with a newline; `bytes_read` counts the newline too.
    Line {
        /// Whether a `\n` ended it.
        terminated: bool,
        /// Bytes consumed from the input.
        bytes_read: usize,
    },
    /// The line is longer than the bound; the buffer holds its first `max_bytes + 1` bytes.
    TooLong,
}

/// Reads one line of at most `max_bytes` bytes (newline excluded) into `buf` (cleared first),
/// never buffering more than `max_bytes + 1` bytes, so that an endless input without newlines
/// (a link to `/dev/zero`) fails fast. The shared bounded reader of every JSON Lines file.
pub fn read_bounded_line<R: BufRead>(
    reader: &mut R,
    max_bytes: usize,
    buf: &mut Vec<u8>,
) -> std::io::Result<BoundedLine> {
    buf.clear();
    let limit = u64::try_from(max_bytes)
        .unwrap_or(u64::MAX)
        .saturating_add(1);
    let n = reader.take(limit).read_until(b'\n', buf)?;
    if n == 0 {
        return Ok(BoundedLine::End);
    }
    if buf.last() == Some(&b'\n') {
        buf.pop();
        return Ok(BoundedLine::Line {
            terminated: true,
            bytes_read: n,
        });
    }
    if buf.len() > max_bytes {
        return Ok(BoundedLine::TooLong);
    }
    Ok(BoundedLine::Line {
        terminated: false,
        bytes_read: n,
    })
}

impl EpisodeFileError {
    fn invalid(path: &Path, line: usize, field: &str, message: impl Into<String>) -> Self {
        EpisodeFileError::Invalid {
            path: path.to_path_buf(),
            line,
            field: field.to_string(),
            message: message.into(),
        }
    }
}

/// Reads every episode of a file, checking the schema version, field types, finite numbers and
/// unique ids. Consistency with the world is checked separately ([`super::check_episode`]).
pub fn read_episodes(path: &Path) -> Result<Vec<Episode>, EpisodeFileError> {
    let io_err = |source| EpisodeFileError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = File::open(path).map_err(io_err)?;
    let mut magic = [0u8; 2];
    let n = file.read(&mut magic).map_err(io_err)?;
    let file = File::open(path).map_err(io_err)?;
    let mut reader: Box<dyn BufRead> = if n == 2 && magic == [0x1f, 0x8b] {
        Box::new(BufReader::new(MultiGzDecoder::new(file)))
    } else {
        Box::new(BufReader::new(file))
    };
    let mut episodes = Vec::new();
    let mut ids = std::collections::HashSet::new();
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        line_no += 1;
        match read_bounded_line(&mut reader, MAX_EPISODE_LINE_BYTES, &mut buf).map_err(io_err)? {
            BoundedLine::End => break,
            BoundedLine::TooLong => {
                return Err(EpisodeFileError::LineTooLong {
                    path: path.to_path_buf(),
                    line: line_no,
                    max_bytes: MAX_EPISODE_LINE_BYTES,
                })
            }
            BoundedLine::Line { .. } => {}
        }
        let bytes = match buf.strip_prefix(UTF8_BOM) {
            Some(rest) if line_no == 1 => rest,
            _ => buf.as_slice(),
        };
        let line = std::str::from_utf8(bytes).map_err(|e| {
            EpisodeFileError::invalid(
                path,
                line_no,
                ".",
                format!(
                    "not UTF-8 text (invalid byte at column {}); episode files are UTF-8 JSON Lines",
                    e.valid_up_to() + 1
                ),
            )
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let episode = parse_line(path, line_no, line)?;
        if !ids.insert(episode.episode_id.clone()) {
            return Err(EpisodeFileError::invalid(
                path,
                line_no,
                "episode_id",
                format!("duplicate episode id {:?}", episode.episode_id),
            ));
        }
        episodes.push(episode);
    }
    if episodes.is_empty() {
        return Err(EpisodeFileError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(episodes)
}

fn parse_line(path: &Path, line_no: usize, line: &str) -> Result<Episode, EpisodeFileError> {
    // Check the version first so that a record of another schema gets that message, not a
    // confusing one about some field.
    let value: serde_json::Value = serde_json::from_str(line).map_err(|e| {
        EpisodeFileError::invalid(path, line_no, ".", format!("not valid JSON: {e}"))
    })?;
    match value.get("schema_version").and_then(|v| v.as_u64()) {
        Some(v) if v == u64::from(EPISODE_SCHEMA_VERSION) => {}
        Some(v) => {
            return Err(EpisodeFileError::invalid(
                path,
                line_no,
                "schema_version",
                format!("version {v} is not supported (this build reads {EPISODE_SCHEMA_VERSION})"),
            ))
        }
        None => {
            return Err(EpisodeFileError::invalid(
                path,
                line_no,
                "schema_version",
                "missing or not an integer",
            ))
        }
    }
    let episode: Episode = serde_path_to_error::deserialize(value).map_err(|e| {
        let field = e.path().to_string();
        let message = e.inner().to_string();
        // A missing field is reported at the parent; name the field itself.
        let field = match message.strip_prefix("missing field `") {
            Some(rest) => rest.trim_end_matches('`').to_string(),
            None => field,
        };
        EpisodeFileError::invalid(path, line_no, &field, message)
    })?;
    validate_values(&episode)
        .map_err(|(field, msg)| EpisodeFileError::invalid(path, line_no, field, msg))?;
    Ok(episode)
}

/// Checks values that the types alone do not constrain.
fn validate_values(e: &Episode) -> Result<(), (&'static str, String)> {
    if e.episode_id.trim().is_empty() {
        return Err(("episode_id", "must not be empty".into()));
    }
    let instruction_chars = e.instruction.chars().count();
    if instruction_chars > MAX_INSTRUCTION_CHARS {
        return Err((
            "instruction",
            format!(
                "{instruction_chars} characters is longer than MAX_INSTRUCTION_CHARS ({MAX_INSTRUCTION_CHARS})"
            ),
        ));
    }
    if !e.start_position_m.iter().all(|v| v.is_finite()) {
        return Err(("start_position_m", "must be finite".into()));
    }
    if !e.start_yaw_rad.is_finite() {
        return Err(("start_yaw_rad", "must be finite".into()));
    }
    if !(e.start_distance_m.is_finite() && e.start_distance_m >= 0.0) {
        return Err((
            "start_distance_m",
            format!("must be finite and >= 0, got {}", e.start_distance_m),
        ));
    }
    if e.target_object_id == 0 {
        return Err(("target_object_id", "instance ids start at 1".into()));
    }
    if e.view_points_m.is_empty() {
        return Err((
            "view_points_m",
            "the goal needs at least one view point".into(),
        ));
    }
    if let Some(i) = e
        .view_points_m
        .iter()
        .position(|p| !p.iter().all(|v| v.is_finite()))
    {
        return Err(("view_points_m", format!("view point {i} is not finite")));
    }
    Ok(())
}

/// Writes episodes as JSON Lines (gzip when the name ends in `.gz`), creating parent folders.
pub fn write_episodes(path: &Path, episodes: &[Episode]) -> Result<(), EpisodeFileError> {
    let io_err = |source| EpisodeFileError::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io_err)?;
    }
    let file = BufWriter::new(File::create(path).map_err(io_err)?);
    let gz = path.extension().is_some_and(|e| e == "gz");
    // Every write, the gzip trailer and the final flush are checked (a full disk is an error,
    // not a silently short file).
    let mut file = if gz {
        let mut encoder = GzEncoder::new(file, flate2::Compression::default());
        write_lines(&mut encoder, episodes).map_err(io_err)?;
        encoder.finish().map_err(io_err)?
    } else {
        let mut file = file;
        write_lines(&mut file, episodes).map_err(io_err)?;
        file
    };
    file.flush().map_err(io_err)
}

fn write_lines<W: Write>(out: &mut W, episodes: &[Episode]) -> std::io::Result<()> {
    for e in episodes {
        let line = serde_json::to_string(e).map_err(std::io::Error::other)?;
        out.write_all(line.as_bytes())?;
        out.write_all(b"\n")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::Category;

    fn sample(id: &str) -> Episode {
        Episode {
            schema_version: EPISODE_SCHEMA_VERSION,
            episode_id: id.into(),
            house_seed: 7,
            house_fingerprint: "0123456789abcdef".into(),
            start_position_m: [1.0, 2.0],
            start_yaw_rad: 0.5,
            target_object_id: 3,
            target_category: Category::Chair,
            instruction: "Search for the chair.".into(),
            start_distance_m: 4.5,
            view_points_m: vec![[3.0, 3.0], [3.25, 3.0]],
        }
    }

    fn write_text(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn round_trip_plain_and_gzip() {
        let dir = tempfile::tempdir().unwrap();
        let eps = vec![sample("a"), sample("b")];
        for name in ["e.jsonl", "e.jsonl.gz"] {
            let p = dir.path().join(name);
            write_episodes(&p, &eps).unwrap();
            assert_eq!(read_episodes(&p).unwrap(), eps);
        }
        let raw = std::fs::read(dir.path().join("e.jsonl.gz")).unwrap();
        assert_eq!(&raw[..2], &[0x1f, 0x8b]);
    }

    fn error_of(text: &str) -> String {
        let dir = tempfile::tempdir().unwrap();
        let p = write_text(&dir, "bad.jsonl", text);
        read_episodes(&p).unwrap_err().to_string()
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let good = serde_json::to_string(&sample("a")).unwrap();
        let wrong_type = good.replace("\"house_seed\":7", "\"house_seed\":\"seven\"");
        let msg = error_of(&format!("{good}\n{wrong_type}\n"));
        assert!(msg.contains("bad.jsonl:2"), "{msg}");
        assert!(msg.contains("house_seed"), "{msg}");

        let missing = good.replace("\"start_yaw_rad\":0.5,", "");
        let msg = error_of(&format!("{missing}\n"));
        assert!(
            msg.contains("bad.jsonl:1") && msg.contains("start_yaw_rad"),
            "{msg}"
        );

        let bad_cat = good.replace("\"chair\"", "\"spaceship\"");
        let msg = error_of(&bad_cat);
        assert!(msg.contains("target_category"), "{msg}");

        let msg = error_of(&format!("{good}\n{{not json\n"));
        assert!(
            msg.contains("bad.jsonl:2") && msg.contains("not valid JSON"),
            "{msg}"
        );

        let version = good.replace("\"schema_version\":1", "\"schema_version\":9");
        let msg = error_of(&version);
        assert!(msg.contains("schema_version") && msg.contains('9'), "{msg}");

        let vp = good.replace("[[3.0,3.0],[3.25,3.0]]", "[]");
        let msg = error_of(&vp);
        assert!(msg.contains("view_points_m"), "{msg}");

        let msg = error_of(&format!("{good}\n{good}\n"));
        assert!(
            msg.contains("bad.jsonl:2") && msg.contains("duplicate"),
            "{msg}"
        );

        let unknown = good.replace("\"house_seed\":7", "\"house_seed\":7,\"colour\":1");
        let msg = error_of(&unknown);
        assert!(msg.contains("colour"), "{msg}");

        assert!(error_of("\n\n").contains("no episode"));
    }

    #[test]
    fn a_byte_order_mark_is_accepted() {
        let dir = tempfile::tempdir().unwrap();
        let good = serde_json::to_string(&sample("a")).unwrap();
        let p = dir.path().join("bom.jsonl");
        std::fs::write(&p, [UTF8_BOM, good.as_bytes(), b"\n"].concat()).unwrap();
        assert_eq!(read_episodes(&p).unwrap(), vec![sample("a")]);
    }

    #[test]
    fn non_utf8_names_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let good = serde_json::to_string(&sample("a")).unwrap();
        let p = dir.path().join("latin1.jsonl");
        let mut bytes = format!("{good}\n").into_bytes();
        bytes.extend_from_slice(b"{\"a\xE9\": 1}\n");
        std::fs::write(&p, bytes).unwrap();
        let msg = read_episodes(&p).unwrap_err().to_string();
        assert!(
            msg.contains("latin1.jsonl:2") && msg.contains("not UTF-8") && msg.contains("column 4"),
            "{msg}"
        );
    }

    #[test]
    fn long_lines_and_instructions_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("long.jsonl");
        std::fs::write(&p, vec![b' '; MAX_EPISODE_LINE_BYTES + 10]).unwrap();
        let err = read_episodes(&p).unwrap_err();
        assert!(
            matches!(err, EpisodeFileError::LineTooLong { line: 1, .. }),
            "{err}"
        );
        let mut e = sample("a");
        e.instruction = "x".repeat(MAX_INSTRUCTION_CHARS + 1);
        let msg = error_of(&serde_json::to_string(&e).unwrap());
        assert!(
            msg.contains("instruction") && msg.contains("MAX_INSTRUCTION_CHARS"),
            "{msg}"
        );
    }

    #[test]
    fn the_bounded_reader_stops_at_the_bound() {
        let mut input: &[u8] = b"ab\ncdef\ngh";
        let mut buf = Vec::new();
        let r = read_bounded_line(&mut input, 3, &mut buf).unwrap();
        assert_eq!(
            (r, buf.as_slice()),
            (
                BoundedLine::Line {
                    terminated: true,
                    bytes_read: 3
                },
                &b"ab"[..]
            )
        );
        assert_eq!(
            read_bounded_line(&mut input, 3, &mut buf).unwrap(),
            BoundedLine::TooLong
        );
        let mut input: &[u8] = b"abc\nxy";
        assert!(matches!(
            read_bounded_line(&mut input, 3, &mut buf).unwrap(),
            BoundedLine::Line {
                terminated: true,
                ..
            }
        ));
        assert_eq!(
            read_bounded_line(&mut input, 3, &mut buf).unwrap(),
            BoundedLine::Line {
                terminated: false,
                bytes_read: 2
            }
        );
        assert_eq!(
            read_bounded_line(&mut input, 3, &mut buf).unwrap(),
            BoundedLine::End
        );
        // An endless input without newlines ends at the bound.
        let mut zeros = std::io::BufReader::new(std::io::repeat(0));
        assert_eq!(
            read_bounded_line(&mut zeros, 1000, &mut buf).unwrap(),
            BoundedLine::TooLong
        );
    }

    #[test]
    fn missing_file_names_the_path() {
        let msg = read_episodes(Path::new("/nonexistent/episodes.jsonl"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("/nonexistent/episodes.jsonl"), "{msg}");
    }
}
