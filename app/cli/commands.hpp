// op-haptics-cli's commands. Each add_* puts its command on the program's CLI11 app: its
// typed options, its help, and a callback that runs it once the whole line has parsed and
// stores its exit status in `status` (0 done; 1 failed; 3 snapshot differs). A usage error
// found while running is a UsageError (status 2).
#pragma once

namespace CLI {
class App;
}

namespace oph::cli {

/// `demo [--out DIR] [--json]`: the bunny pressed through the force-based coupling and the
/// haptic constraint; a table, DIR/demo.png and DIR/forces.png.
void add_demo(CLI::App& app, int& status);

/// `simulate`: step a scene headless and report timing and state (--json: one object).
void add_simulate(CLI::App& app, int& status);

/// `validate --scene S`: check a scene file without running it.
void add_validate(CLI::App& app, int& status);

/// `experiment paper --out DIR`: the paper's evaluation.
void add_experiment(CLI::App& app, int& status);

/// `snapshot --out FILE.png`: offscreen render (OSMesa) and golden comparison.
void add_snapshot(CLI::App& app, int& status);

/// `study --out DIR`: what accuracy costs in time.
void add_study(CLI::App& app, int& status);

/// `hardcases`: run the hard-case catalogue and print its table (--json: one object).
void add_hardcases(CLI::App& app, int& status);

/// `replay LOG.csv`: re-run a recorded session from its tick log and compare the forces.
void add_replay(CLI::App& app, int& status);

/// `trials plan PROTOCOL --participant ID`: a study session's planned trials.
void add_trials(CLI::App& app, int& status);

/// `bench [--quick] [--json]`: the benchmark report, the headline cases in one run.
void add_bench(CLI::App& app, int& status);

/// `device list`: SPIDAR-G6 motor boards on serial ports.
void add_device(CLI::App& app, int& status);

}  // namespace oph::cli
