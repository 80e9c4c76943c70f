#pragma once

namespace oph::cli {

/// `op-haptics-cli simulate ...`; returns the process exit code.
int run_simulate(int argc, char** argv, int first);
void print_simulate_help();

/// `op-haptics-cli experiment paper ...`.
int run_experiment(int argc, char** argv, int first);
void print_experiment_help();

/// `op-haptics-cli validate ...`.
int run_validate(int argc, char** argv, int first);
void print_validate_help();

/// `op-haptics-cli snapshot ...`: offscreen render (OSMesa) and golden comparison.
int run_snapshot(int argc, char** argv, int first);
void print_snapshot_help();
/// `op-haptics-cli study --out DIR ...`: what accuracy costs in time.
int run_study(int argc, char** argv, int first);
void print_study_help();
/// `op-haptics-cli device list ...`: SPIDAR-G6 motor boards on serial ports.
int run_device(int argc, char** argv, int first);
void print_device_help();

}  // namespace oph::cli
