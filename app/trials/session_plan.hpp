// A participant's session planned before its first trial: the block order (practice blocks
// first as listed, then the others as listed or in the balanced Latin square row of the
// participant's index), and every trial with its condition and, for two intervals, whether
// the comparison comes first. All random decisions come from one SeededRng seeded by
// session_seed(study, participant, session), drawn in a fixed sequence, so a plan can be
// rebuilt exactly (a resumed session checks its saved rows against it). A staircase's
// trials are planned up to its max_trials, their level set when each runs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "app/trials/protocol.hpp"

namespace oph::trials {

struct PlannedTrial {
    int index = 0;               ///< over the session, from 0
    std::string block;
    int block_position = 0;      ///< the block's place in this session's order
    int trial_in_block = 0;
    bool practice = false;
    Procedure procedure = Procedure::ConstantStimuli;
    Setting comparison;          ///< constant stimuli: the condition (staircase: set when it runs)
    Setting reference;           ///< two intervals: the reference
    bool comparison_first = true;  ///< two intervals: the comparison is the first interval
    bool adaptive = false;       ///< a staircase trial
    bool break_after = false;    ///< the block's break_every falls after it
};

struct SessionPlan {
    std::string study;
    int version = 1;
    std::uint64_t protocol_hash = 0;
    std::string participant;
    int participant_index = 0;
    int session = 1;
    std::uint64_t seed = 0;
    std::vector<std::string> block_order;
    std::vector<PlannedTrial> trials;
};

/// Pseudonymous ids only: 1 to 32 of A-Z a-z 0-9 _ -; std::invalid_argument naming it.
void check_participant_id(const std::string& id);
/// The number the id ends with ("P07" -> 7), or -1 when it ends with no digit.
int participant_index_of(const std::string& id);

/// The plan; `participant_index` picks the Latin square row (>= 0), session >= 1.
SessionPlan plan_session(const Protocol& protocol, const std::string& participant, int participant_index,
                         int session);

}  // namespace oph::trials
