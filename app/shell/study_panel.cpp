#include "app/shell/study_panel.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>

#include <imgui.h>

#include "app/trials/run/session_files.hpp"

namespace oph::app {

namespace fs = std::filesystem;

namespace {

const ImVec4 kRed(0.85f, 0.1f, 0.1f, 1.0f);
const ImVec4 kGrey(0.45f, 0.45f, 0.45f, 1.0f);

void copy_into(char* out, std::size_t n, const std::string& s) {
    std::snprintf(out, n, "%s", s.c_str());
}

/// The plan of the dialog's fields; std::invalid_argument naming the field.
trials::SessionPlan plan_for(const trials::Protocol& p, const std::string& participant, int index, int session) {
    trials::check_participant_id(participant);
    const int row = index >= 0 ? index : trials::participant_index_of(participant);
    if (row < 0)
        throw std::invalid_argument("participant '" + participant +
                                    "' ends with no number: give the counterbalancing index");
    return trials::plan_session(p, participant, row, session);
}

/// How many rows a saved session's trials.csv holds (its header aside).
int saved_rows(const fs::path& csv) {
    std::ifstream in(csv);
    int n = -1;
    for (std::string line; std::getline(in, line);) ++n;
    return n < 0 ? 0 : n;
}

}  // namespace

StudyUi::StudyUi(AppCore& core, const StudyStart& start, const AppParams& base)
    : core_(core), base_(base), protocol_(trials::load_protocol(start.protocol_path)), fields_(start) {
    base_ = with_device_of(AppCore::defaults_for(protocol_.scene), base);
    core_.load(base_);
    copy_into(participant_, sizeof participant_, start.participant);
    copy_into(experimenter_, sizeof experimenter_, start.experimenter);
    check_dialog();
}

StudyUi::~StudyUi() {
    controller_.reset();  // mid-trial: the attempt saved as aborted, its log closed whole
}

void StudyUi::check_dialog() {
    dialog_ok_ = false;
    try {
        const trials::SessionPlan plan = plan_for(protocol_, participant_, fields_.participant_index, fields_.session);
        const fs::path dir = trials::session_dir(fields_.out_dir, plan.study, plan.participant, plan.session);
        char buf[256];
        if (fs::exists(dir / "session.json")) {
            std::snprintf(buf, sizeof buf, "%s exists: %d rows of %zu planned trials saved; Start resumes it",
                          dir.string().c_str(), saved_rows(dir / "trials.csv"), plan.trials.size());
        } else {
            std::snprintf(buf, sizeof buf, "a new session: %zu planned trials, into %s", plan.trials.size(),
                          dir.string().c_str());
        }
        dialog_status_ = buf;
        dialog_ok_ = true;
    } catch (const std::exception& e) {
        dialog_status_ = e.what();
    }
}

bool StudyUi::start() {
    try {
        fields_.participant = participant_;
        fields_.experimenter = experimenter_;
        const trials::SessionPlan plan = plan_for(protocol_, fields_.participant, fields_.participant_index, fields_.session);
        trials::SessionSetup setup;
        setup.out_dir = fields_.out_dir;
        setup.experimenter = fields_.experimenter;
        setup.device = base_.device;
        setup.device_detail = fields_.device_detail;
        auto session = std::make_unique<trials::StudySession>(protocol_, plan, setup);
        controller_ = std::make_unique<StudyController>(core_, *session, base_);
        session_ = std::move(session);
        error_.clear();
        return true;
    } catch (const std::exception& e) {
        controller_.reset();
        dialog_status_ = e.what();
        dialog_ok_ = false;
        return false;
    }
}

float StudyUi::panel_width_px() const { return started() && !participant_view_ ? 380.0f * ui_scale_ : 0.0f; }

void StudyUi::draw_dialog() {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(vp->Pos.x + 0.5f * vp->Size.x, vp->Pos.y + 0.35f * vp->Size.y), ImGuiCond_Always,
                            ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowSize(ImVec2(560.0f, 0.0f));
    ImGui::Begin("Study session", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoSavedSettings);
    ImGui::PushItemWidth(-270.0f);
    ImGui::Text("study %s v%d (%s)", protocol_.id.c_str(), protocol_.version, fs::path(protocol_.path).filename().c_str());
    if (!protocol_.description.empty()) ImGui::TextWrapped("%s", protocol_.description.c_str());
    ImGui::Separator();
    bool changed = ImGui::InputText("participant (pseudonymous id)", participant_, sizeof participant_);
    changed |= ImGui::InputInt("session", &fields_.session);
    changed |= ImGui::InputInt("counterbalancing index (-1: from the id)", &fields_.participant_index);
    ImGui::InputText("experimenter", experimenter_, sizeof experimenter_);
    if (changed) {
        fields_.session = std::clamp(fields_.session, 1, 1000);
        fields_.participant_index = std::max(fields_.participant_index, -1);
        check_dialog();
    }
    ImGui::TextWrapped("data: %s", fields_.out_dir.c_str());
    if (dialog_ok_)
        ImGui::TextWrapped("%s", dialog_status_.c_str());
    else
        ImGui::TextColored(kRed, "%s", dialog_status_.c_str());
    const bool can_start = dialog_ok_;  // start() may change dialog_ok_: Begin and End must pair
    if (!can_start) ImGui::BeginDisabled();
    if (ImGui::Button("Start")) start();
    if (!can_start) ImGui::EndDisabled();
    ImGui::PopItemWidth();
    ImGui::End();
}

/// Runs an experimenter's action; a file that cannot be written is shown, not thrown
/// through the frame.
template <typename F>
void guarded(std::string& error, F&& action) {
    try {
        action();
    } catch (const std::exception& e) {
        error = e.what();
    }
}

void StudyUi::draw_experimenter_panel() {
    const trials::StudySession& s = *session_;
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(vp->Pos);
    ImGui::SetNextWindowSize(ImVec2(panel_width_px(), vp->Size.y));
    ImGui::Begin("experimenter", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoSavedSettings);
    ImGui::Text("%s  sub-%s  ses-%d", s.plan().study.c_str(), s.plan().participant.c_str(), s.plan().session);
    ImGui::Text("stage: %s%s", to_string(controller_->stage()), controller_->paused() ? " (paused)" : "");
    const float done = s.planned() > 0 ? static_cast<float>(s.current()) / static_cast<float>(s.planned()) : 1.0f;
    char progress[64];
    std::snprintf(progress, sizeof progress, "%d / %d", s.current(), s.planned());
    ImGui::ProgressBar(done, ImVec2(-1.0f, 0.0f), progress);
    ImGui::Text("%d done, %d skipped, %d aborted attempts", s.done(), s.skipped(), s.aborted());
    ImGui::Checkbox("blind (hide the conditions)", &blind_);
    if (!s.complete()) {
        const trials::PlannedTrial& t = s.trial();
        ImGui::Text("trial %d: %s%s", t.index, t.block.c_str(), t.practice ? " (practice)" : "");
        if (!blind_) ImGui::TextWrapped("%s", controller_->condition_text().c_str());
    }
    ImGui::Separator();
    if (ImGui::Button(controller_->paused() ? "Resume" : "Pause"))
        guarded(error_, [&] { controller_->set_paused(!controller_->paused()); });
    ImGui::SameLine();
    const bool can_repeat = controller_->stage() == StudyStage::Interval || controller_->stage() == StudyStage::Respond;
    if (!can_repeat) ImGui::BeginDisabled();
    if (ImGui::Button("Repeat trial")) guarded(error_, [&] { controller_->repeat_trial(); });
    if (!can_repeat) ImGui::EndDisabled();
    ImGui::SameLine();
    if (ImGui::Button("Abort session")) ImGui::OpenPopup("abort?");
    if (ImGui::BeginPopup("abort?")) {
        ImGui::TextUnformatted("End the session now? Running it again resumes it.");
        if (ImGui::Button("Abort the session")) {
            guarded(error_, [&] { controller_->abort_session(); });
            ImGui::CloseCurrentPopup();
        }
        ImGui::EndPopup();
    }
    ImGui::InputText("##note", note_, sizeof note_);
    ImGui::SameLine();
    if (ImGui::Button("Add note") && note_[0] != '\0') {
        guarded(error_, [&] { controller_->note(note_); });
        note_[0] = '\0';
    }
    ImGui::Checkbox("participant view (F2)", &participant_view_);
    ImGui::Separator();
    ImGui::TextUnformatted("upcoming");
    for (const UpcomingTrial& u : controller_->upcoming(8, blind_))
        ImGui::TextColored(u.index == s.current() ? ImVec4(0, 0, 0, 1) : kGrey, "%4d %-14s %s", u.index, u.block.c_str(),
                           blind_ ? "" : u.condition.c_str());
    const HapticRate r = core_.haptic_rate();
    if (r.measured)
        ImGui::Text("haptic %.1f Hz, p99 %.0f us, %lu overruns", r.rate_hz, r.p99_period_us, r.overruns);
    if (!controller_->last_error().empty()) ImGui::TextColored(kRed, "%s", controller_->last_error().c_str());
    if (!error_.empty()) ImGui::TextColored(kRed, "%s", error_.c_str());
    ImGui::End();
}

void StudyUi::draw_prompt() {
    const ImGuiViewport* vp = ImGui::GetMainViewport();
    const float left = panel_width_px();
    ImGui::SetNextWindowPos(ImVec2(vp->Pos.x + left + 0.5f * (vp->Size.x - left), vp->Pos.y + 24.0f), ImGuiCond_Always,
                            ImVec2(0.5f, 0.0f));
    ImGui::SetNextWindowBgAlpha(0.85f);
    ImGui::Begin("participant", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoFocusOnAppearing);
    ImGui::SetWindowFontScale(2.0f);
    ImGui::TextUnformatted(controller_->prompt().c_str());
    if (controller_->stage() == StudyStage::Respond && controller_->intervals() == 1) {
        ImGui::SetNextItemWidth(200.0f);
        if (shown_stage_ != StudyStage::Respond) ImGui::SetKeyboardFocusHere();  // the question has just come
        if (ImGui::InputText("##magnitude", magnitude_, sizeof magnitude_,
                             ImGuiInputTextFlags_CharsDecimal | ImGuiInputTextFlags_EnterReturnsTrue)) {
            char* end = nullptr;
            const double m = std::strtod(magnitude_, &end);
            guarded(error_, [&] {
                if (end != magnitude_ && *end == '\0' && controller_->give_magnitude(m)) magnitude_[0] = '\0';
            });
        }
    }
    ImGui::End();
    shown_stage_ = controller_->stage();
}

void StudyUi::handle_keys() {
    const std::vector<StudyKey> keys = std::move(keys_);
    keys_.clear();
    const bool typing = ImGui::GetIO().WantTextInput;  // a note or a number: the keys are the field's
    for (StudyKey k : keys) {
        if (k == StudyKey::ToggleParticipantView) {
            participant_view_ = !participant_view_;
            continue;
        }
        if (typing || !started()) continue;
        guarded(error_, [&] {
            if (k == StudyKey::Space) controller_->press_space();
            if (k == StudyKey::One) controller_->choose(1);
            if (k == StudyKey::Two) controller_->choose(2);
        });
    }
}

void StudyUi::draw() {
    if (controller_) controller_->poll();
    handle_keys();
    if (!started()) {
        draw_dialog();
        return;
    }
    if (!participant_view_) draw_experimenter_panel();
    draw_prompt();
}

}  // namespace oph::app
