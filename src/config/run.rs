//! `[run]`: the prepared beds `splash run` uses. Any path is accepted here; the run stage
//! reports a bed it cannot read.

use serde::{Deserialize, Serialize};

/// Section `[run]`: what `splash run` uses beyond the physics. No stage output depends on it.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// A prepared bed to use instead of generating and relaxing one; a relative path is taken
    /// from the config file's folder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bed: Option<String>,
    /// Several prepared beds instead (paths as for `bed`): injection k of every cell runs on
    /// bed k mod their number, so the statistics include bed-to-bed variation.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub beds: Vec<String>,
}
