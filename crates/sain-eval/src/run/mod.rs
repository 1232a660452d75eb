//! Running episodes: one agent in one world (`agent_run`), the parallel batch, the plan of a run and its shards, the episode sets, the model backends, the oracles, the expert reference and scoring.

pub mod agent_run;
pub mod batch;
pub mod eval_set;
pub mod model_set;
pub mod oracle;
pub mod outcome;
pub mod reference;
pub mod run_plan;
pub mod shard;
pub mod shard_env;
