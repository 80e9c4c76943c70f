// The level-setting procedure of an adaptive block, whichever it is: an n-up/m-down
// staircase (staircase.hpp) or QUEST (quest.hpp). The session runner and the app's study
// mode ask it for the next trial's level, tell it each answer, and rebuild it on resume by
// replaying the saved answers.
#pragma once

#include <variant>

#include "app/trials/protocol.hpp"
#include "app/trials/quest.hpp"
#include "app/trials/staircase.hpp"

namespace oph::trials {

class AdaptiveTrack {
public:
    /// The block's staircase or QUEST (std::logic_error for a non-adaptive block).
    explicit AdaptiveTrack(const Block& block);

    double level() const;
    /// The answer to the trial at `level` (the level() it was given).
    void respond(double level, bool correct);
    bool finished() const;
    int trials() const;
    /// The running threshold estimate, in the parameter's units: the staircase's mean of
    /// late reversals (NaN before any), or QUEST's posterior mean.
    double estimate() const;

private:
    std::variant<Staircase, Quest> track_;
};

}  // namespace oph::trials
