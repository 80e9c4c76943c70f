// The window's study mode (Dear ImGui, no GL; issue 14, docs/trials.md "The app's study
// mode"): the session dialog, then the experimenter panel beside the participant's view.
//   - The dialog takes the participant id, session number, counterbalancing index and
//     experimenter, says whether that session is new or what a saved one holds, and starts
//     (or resumes) it. A saved session of another plan is refused, never overwritten.
//   - The experimenter panel: progress, the current and upcoming trials (their conditions
//     hidden in blind mode), pause, repeat the trial, timestamped notes, abort the session.
//   - The participant sees the object and one prompt, and answers by key: SPACE begins a
//     trial, ends an interval and ends a break; 1 or 2 picks the stiffer interval; a number
//     and ENTER gives a magnitude. The participant view hides the experimenter panel.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "app/core/app_core.hpp"
#include "app/study_mode/study_controller.hpp"
#include "app/trials/protocol.hpp"

namespace oph::app {

/// The session a study starts with (the command line's, editable in the dialog).
struct StudyStart {
    std::string protocol_path;
    std::string out_dir = "studies";
    std::string participant;
    int session = 1;
    int participant_index = -1;   ///< -1: the number the id ends with
    std::string experimenter;
    std::string device_detail;    ///< for session.json (the device's frame, its port)
};

/// The keys the study mode answers, as the window's key callback queues them (a press and
/// its release inside one frame would be lost to a per-frame key poll).
enum class StudyKey { Space, One, Two, ToggleParticipantView };

class StudyUi {
public:
    /// Reads the protocol (SceneError / std::runtime_error naming the file and line) and
    /// loads its scene into `core` with `base`'s device.
    StudyUi(AppCore& core, const StudyStart& start, const AppParams& base);
    ~StudyUi();

    /// Starts (or resumes) the session of the dialog's fields; false with the reason in the
    /// dialog when it cannot (a bad id, another plan's saved session, an unwritable DIR).
    bool start();
    bool started() const { return controller_ != nullptr; }
    /// The dialog's line: what the session holds, or why it cannot start.
    const std::string& status() const { return dialog_status_; }

    /// Queues a key press for the next draw() (any thread that draws: the window's).
    void key(StudyKey k) { keys_.push_back(k); }
    /// Builds this frame's windows (ImGui::NewFrame called) and handles the queued keys
    /// (dropped while a text field has the keyboard: a note's spaces are the note's).
    void draw();
    /// The experimenter panel's width (0 in the participant view or before the start: the
    /// dialog floats over the view).
    float panel_width_px() const;
    void set_participant_view(bool on) { participant_view_ = on; }
    /// The UI's scale (high-DPI): the panel's width scales with it.
    void set_ui_scale(float scale) { ui_scale_ = scale; }
    bool participant_view() const { return participant_view_; }
    const StudyController* controller() const { return controller_.get(); }

private:
    void draw_dialog();
    void draw_experimenter_panel();
    void draw_prompt();
    void handle_keys();
    void check_dialog();

    AppCore& core_;
    AppParams base_;
    trials::Protocol protocol_;
    StudyStart fields_;
    char participant_[40] = {};
    char experimenter_[64] = {};
    char note_[256] = {};
    char magnitude_[32] = {};
    std::string dialog_status_;
    bool dialog_ok_ = false;
    bool blind_ = false;
    bool participant_view_ = false;
    float ui_scale_ = 1.0f;
    StudyStage shown_stage_ = StudyStage::Ready;  ///< the stage the prompt last showed
    std::string error_;
    std::vector<StudyKey> keys_;
    std::unique_ptr<trials::StudySession> session_;
    std::unique_ptr<StudyController> controller_;
};

}  // namespace oph::app
