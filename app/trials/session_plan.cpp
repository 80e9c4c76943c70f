#include "app/trials/session_plan.hpp"

#include <stdexcept>

namespace oph::trials {

void check_participant_id(const std::string& id) {
    bool ok = !id.empty() && id.size() <= 32;
    for (const char c : id)
        ok = ok && ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-');
    if (!ok)
        throw std::invalid_argument("participant '" + id +
                                    "': expected a pseudonymous id of 1 to 32 letters, digits, _ or - (no names)");
}

int participant_index_of(const std::string& id) {
    std::size_t k = id.size();
    while (k > 0 && id[k - 1] >= '0' && id[k - 1] <= '9') --k;
    if (k == id.size() || id.size() - k > 9) return -1;
    return std::stoi(id.substr(k));
}

namespace {

/// The blocks in this session's order: indices into protocol.blocks.
std::vector<int> block_order(const Protocol& p, int participant_index) {
    std::vector<int> practice, main;
    for (int k = 0; k < static_cast<int>(p.blocks.size()); ++k)
        (p.blocks[static_cast<std::size_t>(k)].practice ? practice : main).push_back(k);
    std::vector<int> order = practice;
    if (p.latin_square && main.size() > 1) {
        for (const int j : latin_square_row(static_cast<int>(main.size()), participant_index))
            order.push_back(main[static_cast<std::size_t>(j)]);
    } else {
        order.insert(order.end(), main.begin(), main.end());
    }
    return order;
}

void plan_block(const Block& b, int position, SeededRng& rng, SessionPlan& plan) {
    std::vector<Setting> conditions;
    std::vector<int> sequence;
    if (!is_adaptive(b.procedure)) {
        conditions = b.conditions();
        sequence = order_trials(static_cast<int>(conditions.size()), b.repeats, b.order, rng);
    } else {
        const int bound = b.procedure == Procedure::Staircase ? b.staircase.max_trials : b.quest.n_trials;
        sequence.assign(static_cast<std::size_t>(bound), -1);
    }
    for (std::size_t t = 0; t < sequence.size(); ++t) {
        PlannedTrial pt;
        pt.index = static_cast<int>(plan.trials.size());
        pt.block = b.name;
        pt.block_position = position;
        pt.trial_in_block = static_cast<int>(t);
        pt.practice = b.practice;
        pt.procedure = b.procedure;
        pt.adaptive = is_adaptive(b.procedure);
        if (!pt.adaptive) pt.comparison = conditions[static_cast<std::size_t>(sequence[t])];
        if (b.intervals == 2) {
            pt.reference = b.reference;
            pt.comparison_first = rng.below(2) == 0;  // logged: the participant cannot learn it
        }
        pt.break_after = b.break_every > 0 && (t + 1) % static_cast<std::size_t>(b.break_every) == 0 &&
                         t + 1 < sequence.size();
        plan.trials.push_back(std::move(pt));
    }
}

}  // namespace

SessionPlan plan_session(const Protocol& protocol, const std::string& participant, int participant_index,
                         int session) {
    check_participant_id(participant);
    if (participant_index < 0)
        throw std::invalid_argument("participant index " + std::to_string(participant_index) + ": must be 0 or more");
    if (session < 1 || session > 1000)
        throw std::invalid_argument("session " + std::to_string(session) + ": must be in [1, 1000]");
    SessionPlan plan;
    plan.study = protocol.id;
    plan.version = protocol.version;
    plan.protocol_hash = protocol.hash;
    plan.participant = participant;
    plan.participant_index = participant_index;
    plan.session = session;
    plan.seed = session_seed(protocol.id, participant, session);
    SeededRng rng(plan.seed);
    const std::vector<int> order = block_order(protocol, participant_index);
    for (std::size_t k = 0; k < order.size(); ++k) {
        const Block& b = protocol.blocks[static_cast<std::size_t>(order[k])];
        plan.block_order.push_back(b.name);
        plan_block(b, static_cast<int>(k), rng, plan);
    }
    return plan;
}

}  // namespace oph::trials
