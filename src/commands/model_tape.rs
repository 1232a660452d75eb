//! `--record-models DIR` and `--replay-models DIR` of `sain run` and `sain eval`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use sain_eval::run::model_set::ModelSource;
use sain_eval::run::oracle::OracleSource;
use sain_models::http::{ModelTape, TapeMode};

/// Options that record or replay every model request.
#[derive(Debug, Clone, Default, Args)]
pub struct ModelTapeArgs {
    /// Store every model request and its answer in DIR (content-addressed files), so that
    /// the run can be replayed offline with --replay-models.
    #[arg(long, value_name = "DIR", conflicts_with = "replay_models")]
    pub record_models: Option<PathBuf>,
    /// Answer every model request from DIR (made with --record-models) and send nothing: a
    /// recorded run again, bit for bit (wall times aside), with no server.
    #[arg(long, value_name = "DIR")]
    pub replay_models: Option<PathBuf>,
}

impl ModelTapeArgs {
    /// `source` and `oracle` recording or replaying as asked, and the tape; an error when a
    /// tape is asked for but nothing is served over HTTP (the built-in models and the rules
    /// oracle have nothing to record).
    pub fn apply(
        &self,
        source: ModelSource,
        oracle: OracleSource,
    ) -> Result<(ModelSource, OracleSource, Option<ModelTape>)> {
        let tape = match (&self.record_models, &self.replay_models) {
            (Some(dir), _) => ModelTape::record(dir).context("--record-models")?,
            (None, Some(dir)) => ModelTape::replay(dir).context("--replay-models")?,
            (None, None) => return Ok((source, oracle, None)),
        };
        if !source.uses_http() && !oracle.uses_http() {
            bail!(
                "--{}-models: nothing is served over HTTP ([models] perception, vlm and language are all \"builtin\" and [oracle] kind is not \"http\"), so there is nothing to {}",
                mode_word(tape.mode()),
                mode_word(tape.mode())
            );
        }
        eprintln!(
            "{} model requests {} {}",
            match tape.mode() {
                TapeMode::Record => "recording",
                TapeMode::Replay => "replaying",
            },
            match tape.mode() {
                TapeMode::Record => "to",
                TapeMode::Replay => "from",
            },
            tape.dir().display()
        );
        Ok((source.with_tape(&tape), oracle.with_tape(&tape), Some(tape)))
    }
}

fn mode_word(mode: TapeMode) -> &'static str {
    match mode {
        TapeMode::Record => "record",
        TapeMode::Replay => "replay",
    }
}

/// After a run: the tape's summary, and an error when a replay met requests the tape did not
/// hold (its records then differ from the recorded run's; they are kept all the same).
pub fn finish(tape: Option<&ModelTape>) -> Result<()> {
    let Some(tape) = tape else {
        return Ok(());
    };
    match tape.mode() {
        TapeMode::Record => {
            eprintln!(
                "recorded {} distinct model request(s) in {}",
                tape.len(),
                tape.dir().display()
            );
            Ok(())
        }
        TapeMode::Replay => match tape.misses() {
            0 => Ok(()),
            misses => bail!(
                "the replay is not the recorded run: {misses} model request(s) were not in {} (the first: {}); a prompt, setting or episode differs from the recording's; record again with --record-models",
                tape.dir().display(),
                tape.first_miss().unwrap_or_default()
            ),
        },
    }
}
