// auv-sim: a whole simulated mission from a scenario file, with ground truth (docs/tools/auv-sim.md).
#pragma once

#include "core/cli.h"

namespace auvkit::tools {

const core::ToolSpec& auv_sim_spec();
core::ExitCode run_auv_sim(core::Invocation& inv);
int auv_sim_main(int argc, char** argv);

}  // namespace auvkit::tools
