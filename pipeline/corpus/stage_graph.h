#pragma once
// The per-log stage graph, read from the stages' own declarations (name, upstream_stages(),
// optional_upstream_stages(), config_sections(), needed_for()) so it is written down once, in
// C++. The Makefile's per-log rules come from it (tbv-stage-graph --make, generated into the
// build folder), and tests check the facts other code keeps about it (the shard stage's
// required stages per viewpoint, the corpus's config sections) against it.
#include <memory>
#include <string>
#include <vector>

#include "core/stage_runner.h"

namespace tbv {

/// Every per-log stage, each after its upstreams (the order make and the docs list them in).
const std::vector<std::unique_ptr<Stage>>& log_stages();

/// The stages nothing else lists as an upstream: a log's chain is done when they are.
std::vector<std::string> terminal_stages();

/// Every stage the given stage depends on, directly or through others (required and optional).
std::vector<std::string> all_upstreams_of(const std::string& stage);

/// The union of the config sections of every per-log stage, sorted.
std::vector<std::string> all_config_sections();

/// The Makefile fragment: LOG_STAGES, upstream_<stage> ("?name" for an optional upstream) and
/// TERMINAL_STAGES.
std::string stage_graph_makefile();

/// A readable table: stage, upstreams, config sections, views.
std::string stage_graph_table();

}  // namespace tbv
