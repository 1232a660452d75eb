//! A person as the oracle: each question is printed with the agent's current view saved as
//! a PNG beside it, and the answer typed at the terminal is the oracle's reply.
//!
//! The person is shown the target's facts before the first question (they play the
//! benchmark's NPC, who knows the object). An empty line leaves the answer to the rules
//! oracle; the end of the input is an error, so the rules answer that question and the rest.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use sain_sim::oracle::{Answerer, AnswererError, OracleBriefing, Reply};

/// The longest answer line read, bytes (a pasted file is cut, not buffered whole).
pub const MAX_ANSWER_BYTES: u64 = 4096;

/// The person at a terminal: answers are read from `input`, prompts go to `output`, views
/// are saved in `views_dir` as `question_01.png`, `question_02.png`, ...
pub struct TerminalOracle {
    input: Box<dyn BufRead + Send>,
    output: Box<dyn Write + Send>,
    views_dir: PathBuf,
    briefed: bool,
    closed: bool,
}

impl TerminalOracle {
    /// A person reading `output` and typing into `input`; the views go to `views_dir`
    /// (created when needed).
    pub fn new(
        input: Box<dyn BufRead + Send>,
        output: Box<dyn Write + Send>,
        views_dir: &Path,
    ) -> Self {
        Self {
            input,
            output,
            views_dir: views_dir.to_path_buf(),
            briefed: false,
            closed: false,
        }
    }

    /// The person at this process's terminal (stdin and stderr, so that the run's own
    /// output on stdout stays clean).
    pub fn stdio(views_dir: &Path) -> Self {
        Self::new(
            Box::new(std::io::BufReader::new(std::io::stdin())),
            Box::new(std::io::stderr()),
            views_dir,
        )
    }

    /// The file the view of question `index` (0-based) is saved to.
    pub fn view_path(&self, index: u32) -> PathBuf {
        self.views_dir
            .join(format!("question_{:02}.png", index.saturating_add(1)))
    }

    fn say(&mut self, text: &str) -> Result<(), AnswererError> {
        self.output
            .write_all(text.as_bytes())
            .and_then(|()| self.output.flush())
            .map_err(|e| AnswererError(format!("cannot write to the terminal: {e}")))
    }

    fn read_line(&mut self) -> Result<Option<String>, AnswererError> {
        let mut bytes = Vec::new();
        let read = std::io::Read::take(&mut *self.input, MAX_ANSWER_BYTES)
            .read_until(b'\n', &mut bytes)
            .map_err(|e| AnswererError(format!("cannot read the answer: {e}")))?;
        if read == 0 {
            return Ok(None);
        }
        if !bytes.ends_with(b"\n") {
            // Cut at the bound: drop the rest of the line.
            let mut rest = Vec::new();
            let _ = self.input.read_until(b'\n', &mut rest);
        }
        Ok(Some(String::from_utf8_lossy(&bytes).trim().to_string()))
    }
}

impl Answerer for TerminalOracle {
    fn name(&self) -> &str {
        "human oracle"
    }

    fn answer(&mut self, briefing: &OracleBriefing) -> Result<Reply, AnswererError> {
        if self.closed {
            return Err(AnswererError("the terminal's input has ended".into()));
        }
        if !self.briefed {
            self.briefed = true;
            let facts = super::http::annotation_facts(briefing.target);
            self.say(&format!(
                "You are the oracle. The agent was told: \"{}\"\nThe object it must find:\n{facts}\n",
                briefing.instruction
            ))?;
        }
        std::fs::create_dir_all(&self.views_dir).map_err(|e| {
            AnswererError(format!(
                "cannot create the views folder {}: {e}",
                self.views_dir.display()
            ))
        })?;
        let view_path = self.view_path(briefing.question_index);
        let view = briefing.view;
        image::RgbImage::from_raw(view.width_px(), view.height_px(), view.as_raw().to_vec())
            .ok_or_else(|| "the view's buffer has the wrong size".to_string())
            .and_then(|png| png.save(&view_path).map_err(|e| e.to_string()))
            .map_err(|e| {
                AnswererError(format!("cannot save the view {}: {e}", view_path.display()))
            })?;
        self.say(&format!(
            "\nQuestion {} (after {} steps; the rules read it as {}):\n  {}\nThe agent's view: {}\nYour answer (an empty line lets the rules answer): ",
            briefing.question_index + 1,
            briefing.step_index,
            briefing.kind_by_rules.name(),
            briefing.question,
            view_path.display()
        ))?;
        match self.read_line()? {
            None => {
                self.closed = true;
                Err(AnswererError("the terminal's input has ended".into()))
            }
            Some(line) if line.is_empty() => Ok(Reply::ByRules(briefing.kind_by_rules)),
            Some(line) => Ok(Reply::Text {
                kind: briefing.kind_by_rules,
                text: line,
            }),
        }
    }
}
