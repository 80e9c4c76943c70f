#include "app/trials/adaptive.hpp"

#include <stdexcept>

namespace oph::trials {
namespace {

std::variant<Staircase, Quest> track_of(const Block& b) {
    if (b.procedure == Procedure::Staircase) return Staircase(b.staircase);
    if (b.procedure == Procedure::Quest) return Quest(b.quest);
    throw std::logic_error("block '" + b.name + "' is not adaptive");
}

}  // namespace

AdaptiveTrack::AdaptiveTrack(const Block& block) : track_(track_of(block)) {}

double AdaptiveTrack::level() const {
    return std::visit([](const auto& t) { return t.level(); }, track_);
}

void AdaptiveTrack::respond(double level, bool correct) {
    if (auto* s = std::get_if<Staircase>(&track_))
        s->respond(correct);  // a staircase answers at its own level
    else
        std::get<Quest>(track_).respond(level, correct);
}

bool AdaptiveTrack::finished() const {
    return std::visit([](const auto& t) { return t.finished(); }, track_);
}

int AdaptiveTrack::trials() const {
    return std::visit([](const auto& t) { return t.trials(); }, track_);
}

double AdaptiveTrack::estimate() const {
    return std::visit([](const auto& t) { return t.threshold(); }, track_);
}

}  // namespace oph::trials
