// tbv-stage-graph: the per-log stage graph as the stages declare it (pipeline/corpus/stage_graph.h).
// The build writes `tbv-stage-graph --make` to <build>/stage_graph.mk, which the Makefile includes.
#include <cstdio>

#include "core/tool_cli.h"
#include "corpus/stage_graph.h"

int main(int argc, char** argv) {
  tbv::ToolCli cli({"tbv-stage-graph",
                    "Prints the per-log stages in run order with their upstream stages, the config sections "
                    "they read and the views that need them, as the stages declare them.",
                    {},
                    false});
  bool make = false;
  cli.app().add_flag("--make", make,
                     "Print the Makefile fragment (LOG_STAGES, upstream_<stage>, TERMINAL_STAGES)");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    std::printf("%s", make ? tbv::stage_graph_makefile().c_str() : tbv::stage_graph_table().c_str());
    return tbv::kExitOk;
  });
}
