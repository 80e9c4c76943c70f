// A study protocol, read from TOML (docs/trials.md): the study's identity, its scene and
// coupling, and its blocks. Each block varies scene or coupling parameters (its factors,
// crossed) by a procedure: the method of constant stimuli (every condition, `repeats` times,
// in an order, two intervals: which was stiffer?), an n-up/m-down staircase or QUEST on one
// parameter (two intervals), or magnitude estimation (every condition, one interval, a
// number for how stiff it felt). Two intervals are a reference and a comparison, in a
// random order that is logged. Counterbalancing
// orders the non-practice blocks by a balanced Latin square row chosen by participant index.
// Every error is "FILE:LINE: KEY = VALUE: what was expected".
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "app/trials/quest.hpp"
#include "app/trials/staircase.hpp"
#include "app/trials/trial_order.hpp"

namespace oph::trials {

/// The parameters a factor may vary, with their units and ranges (docs/trials.md).
struct ParameterInfo {
    const char* key;         ///< "stiffness", "k_f", "k_c", "b_f", "iterations", "coupling"
    const char* unit;
    double min, max;         ///< numeric range (unused for coupling)
    bool integer;
    bool text;               ///< coupling: a coupling key, not a number
};
const std::vector<ParameterInfo>& parameters();
const ParameterInfo* find_parameter(const std::string& key);

/// One level of a parameter: a number, or for `coupling` a coupling key.
struct Level {
    double number = 0.0;
    std::string text;
    std::string str() const;  ///< "0.5", "constraint"
    bool operator==(const Level&) const = default;
};

/// Parameter = level pairs, in the protocol's order.
using Setting = std::vector<std::pair<std::string, Level>>;
/// "stiffness 0.5, k_f 300" ("" for none).
std::string setting_text(const Setting& setting);

enum class Procedure { ConstantStimuli, Staircase, Quest, MagnitudeEstimation };
/// "constant-stimuli", "staircase", "quest", "magnitude-estimation".
const char* to_string(Procedure p);
/// A staircase or QUEST: the level of each trial is set when it runs.
inline bool is_adaptive(Procedure p) { return p == Procedure::Staircase || p == Procedure::Quest; }

struct Block {
    std::string name;
    bool practice = false;
    Procedure procedure = Procedure::ConstantStimuli;
    Order order = Order::Random;
    int repeats = 1;
    int break_every = 0;           ///< a break after every N trials (0: none)
    int intervals = 1;             ///< 1, or 2: reference and comparison in a random order
    std::vector<std::pair<std::string, std::vector<Level>>> factors;  ///< constant stimuli, magnitudes: crossed
    Setting reference;             ///< two intervals: the reference's values
    std::string adaptive_parameter;  ///< staircase, QUEST: the parameter its level sets
    StaircaseSettings staircase;
    QuestSettings quest;             ///< offset: the reference's value of adaptive_parameter
    /// The conditions: every combination of the factors' levels, the first factor slowest.
    std::vector<Setting> conditions() const;
};

struct Protocol {
    std::string path;              ///< where it was read from
    std::string id;
    int version = 1;
    std::string description;
    std::string scene;             ///< a shipped scene name, or a path (absolute after loading)
    std::string coupling = "constraint";
    bool latin_square = false;     ///< counterbalance the non-practice blocks
    std::vector<Block> blocks;
    std::uint64_t hash = 0;        ///< FNV-1a 64 of the file's bytes
};

/// Reads and validates a protocol file; std::runtime_error "FILE:LINE: ..." naming the key.
Protocol load_protocol(const std::string& path);
/// The same for text in memory; `path` names it and locates a relative scene.
Protocol load_protocol_text(std::string_view text, const std::string& path);

}  // namespace oph::trials
