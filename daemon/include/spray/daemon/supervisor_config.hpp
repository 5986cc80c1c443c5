#pragma once
// Reads the [supervisor] table of a rig's config into a SupervisorConfig. Times are written in
// milliseconds in the file ("pressure_stale_ms = 5"); absent keys keep the Rig A defaults.
// Configuration time: throws ConfigError at the offending key.
#include "spray/daemon/config_document.hpp"
#include "spray/daemon/supervisor.hpp"

namespace spray::daemon {

// `view` is the [supervisor] table itself (e.g. doc.root().optional_table("supervisor")).
SupervisorConfig load_supervisor_config(const ConfigView& view,
                                        const SupervisorConfig& defaults = {});

}  // namespace spray::daemon
