//! The report's sections, one file each, in the order of the document. Each appends its HTML
//! to the document; a section with nothing to show says why instead of failing.

pub mod disturbed;
pub mod inputs;
pub mod maps;
pub mod safety;
pub mod simple;
pub mod table_one;
pub mod timing;
pub mod versus;

use multicruise_planner::Protocol;

use super::paper::PaperResults;

/// How the report names a protocol.
pub fn protocol_label(p: Protocol) -> &'static str {
    match p {
        Protocol::MultiCruise => "MultiCruise",
        Protocol::LaneFollowing => "lane following (baseline)",
        Protocol::LaneFollowingAcc => "lane following with ACC (baseline)",
    }
}

/// Display name of a map: the paper's letter where Table I has it.
pub fn map_label(paper: &PaperResults, map: &str) -> String {
    paper
        .letter(map)
        .map_or_else(|| map.to_owned(), |l| format!("{l} ({map})"))
}
