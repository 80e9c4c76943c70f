#include "app/trials/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "engine/fnv1a.hpp"
#include "engine/scene_reader.hpp"
#include "engine/scenes.hpp"

namespace oph::trials {
namespace {

/// A level of `p` read from a TOML value; fails through `r` naming `key`.
Level level_of(const toml::node& n, const ParameterInfo& p, TableReader& r, const std::string& key) {
    Level l;
    if (p.text) {
        const auto* s = n.as_string();
        if (!s) r.fail(key, "expected coupling keys (\"force\", \"constraint\", \"xpbd\")");
        l.text = s->get();
        if (l.text != "force" && l.text != "constraint" && l.text != "xpbd")
            r.fail(key, "'" + l.text + "' is not a coupling: expected force, constraint or xpbd");
        return l;
    }
    if (const auto* f = n.as_floating_point())
        l.number = f->get();
    else if (const auto* i = n.as_integer())
        l.number = static_cast<double>(i->get());
    else
        r.fail(key, std::string("expected numbers in ") + p.unit);
    std::ostringstream range;
    range << "each level must be " << (p.integer ? "an integer " : "") << "in [" << p.min << ", " << p.max << "] "
          << p.unit;
    if (!std::isfinite(l.number) || l.number < p.min || l.number > p.max) r.fail(key, range.str());
    if (p.integer && l.number != std::floor(l.number)) r.fail(key, range.str());
    return l;
}

const ParameterInfo& parameter_or_fail(TableReader& r, const std::string& key, const std::string& name) {
    const ParameterInfo* p = find_parameter(name);
    if (!p) {
        std::string known;
        for (const ParameterInfo& q : parameters()) known += (known.empty() ? "" : ", ") + std::string(q.key);
        r.fail(key, "'" + name + "' is not a parameter a trial can vary (" + known + ")");
    }
    return *p;
}

/// [block.factors]: parameter = [levels], crossed in the order written.
void read_factors(Block& b, TableReader& r) {
    const toml::table* t = r.table("factors");
    if (!t) return;
    TableReader fr(*t, r.prefix() + ".factors", r.file());
    // in the order written (toml++ keeps a table's keys sorted): by source position
    std::vector<std::pair<std::string, const toml::node*>> written;
    for (const auto& [key, node] : *t) written.emplace_back(std::string(key.str()), &node);
    std::stable_sort(written.begin(), written.end(), [](const auto& a, const auto& b) {
        const toml::source_region &ra = a.second->source(), &rb = b.second->source();
        return ra.begin.line != rb.begin.line ? ra.begin.line < rb.begin.line : ra.begin.column < rb.begin.column;
    });
    for (const auto& [name, node_ptr] : written) {
        const toml::node& node = *node_ptr;
        const ParameterInfo& p = parameter_or_fail(fr, name, name);
        (void)fr.raw(name);
        const auto* a = node.as_array();
        if (!a || a->empty()) fr.fail(name, "expected a non-empty array of levels");
        std::vector<Level> levels;
        for (const toml::node& e : *a) levels.push_back(level_of(e, p, fr, name));
        for (std::size_t i = 0; i < levels.size(); ++i)
            for (std::size_t j = i + 1; j < levels.size(); ++j)
                if (levels[i] == levels[j]) fr.fail(name, "level " + levels[i].str() + " is listed twice");
        b.factors.emplace_back(name, std::move(levels));
    }
    fr.finish();
}

/// [block.reference]: parameter = level, for the reference interval.
void read_reference(Block& b, TableReader& r) {
    const toml::table* t = r.table("reference");
    if (!t) return;
    TableReader rr(*t, r.prefix() + ".reference", r.file());
    for (const auto& [key, node] : *t) {
        const std::string name(key.str());
        const ParameterInfo& p = parameter_or_fail(rr, name, name);
        (void)rr.raw(name);
        b.reference.emplace_back(name, level_of(node, p, rr, name));
    }
    rr.finish();
}

StaircaseSettings read_staircase(TableReader& r, const ParameterInfo& p) {
    const toml::table* t = r.table("staircase");
    if (!t) r.fail("staircase", "a staircase block needs a [block.staircase] table");
    TableReader sr(*t, r.prefix() + ".staircase", r.file());
    StaircaseSettings s;
    s.min = sr.number("min").value_or(p.min);
    s.max = sr.number("max").value_or(p.max);
    s.start = sr.number("start").value_or(s.max);
    s.n_up = static_cast<int>(sr.require_range("n_up", sr.integer("n_up").value_or(1), 1, 10));
    s.n_down = static_cast<int>(sr.require_range("n_down", sr.integer("n_down").value_or(2), 1, 10));
    if (const auto v = sr.numbers("step_sizes")) s.step_sizes = *v;
    if (const auto v = sr.string("step_type")) {
        try {
            s.step_type = parse_step_type(*v);
        } catch (const std::invalid_argument&) {
            sr.fail("step_type", "expected lin, log or db");
        }
    }
    s.n_reversals = static_cast<int>(sr.require_range("n_reversals", sr.integer("n_reversals").value_or(8), 1, 1000));
    s.n_trials = static_cast<int>(sr.require_range("n_trials", sr.integer("n_trials").value_or(40), 1, 100000));
    s.max_trials = static_cast<int>(
        sr.require_range("max_trials", sr.integer("max_trials").value_or(3LL * s.n_trials), s.n_trials, 100000));
    s.discard_reversals =
        static_cast<int>(sr.require_range("discard_reversals", sr.integer("discard_reversals").value_or(2), 0, 1000));
    if (s.min < p.min || s.max > p.max) {
        std::ostringstream m;
        m << "min = " << s.min << ", max = " << s.max << ": " << p.key << " must stay in [" << p.min << ", " << p.max
          << "] " << p.unit;
        sr.fail("min", m.str());
    }
    if (const std::string e = staircase_problem(s); !e.empty()) sr.fail("start", e);
    sr.finish();
    return s;
}

/// [block.quest]: the prior, the Weibull and the bounds; `offset` is the reference's value.
QuestSettings read_quest(TableReader& r, const ParameterInfo& p, double offset) {
    const toml::table* t = r.table("quest");
    if (!t) r.fail("quest", "a quest block needs a [block.quest] table");
    TableReader qr(*t, r.prefix() + ".quest", r.file());
    QuestSettings q;
    q.offset = offset;
    q.max = qr.number("max").value_or(p.max);
    q.min = qr.number("min").value_or(offset + 0.01 * (q.max - offset));
    q.start = qr.number("start").value_or(0.5 * (q.min + q.max));
    q.start_sd = qr.number("start_sd").value_or(q.start_sd);
    q.p_threshold = qr.number("p_threshold").value_or(q.p_threshold);
    q.beta = qr.number("beta").value_or(q.beta);
    q.delta = qr.number("delta").value_or(q.delta);
    q.gamma = qr.number("gamma").value_or(q.gamma);
    q.grain = qr.number("grain").value_or(q.grain);
    q.range = qr.number("range").value_or(q.range);
    q.n_trials = static_cast<int>(qr.require_range("n_trials", qr.integer("n_trials").value_or(40), 1, 100000));
    if (q.min < p.min || q.max > p.max) {
        std::ostringstream m;
        m << "min = " << q.min << ", max = " << q.max << ": " << p.key << " must stay in [" << p.min << ", " << p.max
          << "] " << p.unit;
        qr.fail("min", m.str());
    }
    if (const std::string e = quest_problem(q); !e.empty()) {
        const std::string field = e.substr(0, e.find(' '));
        if (qr.has(field)) qr.fail(field, e);
        if (!(q.max > offset)) r.fail("reference", e + " (the reference is at or above the quest's max)");
        qr.fail(qr.has("start") ? "start" : "max", e);
    }
    qr.finish();
    return q;
}

/// The reference's value of `name`, if it has one.
std::optional<double> reference_value(const Block& b, const std::string& name) {
    for (const auto& [k, v] : b.reference)
        if (k == name) return v.number;
    return std::nullopt;
}

/// Each procedure's number of intervals, factors and tables.
void check_procedure_shape(const Block& b, TableReader& r) {
    const bool crossed = b.procedure == Procedure::ConstantStimuli || b.procedure == Procedure::MagnitudeEstimation;
    if (crossed && b.factors.empty()) r.fail("factors", std::string("a ") + to_string(b.procedure) + " block needs [block.factors]");
    if (!crossed && !b.factors.empty()) r.fail("factors", "an adaptive block steps its parameter: it takes no factors");
    if (b.procedure != Procedure::Staircase && r.has("staircase")) r.fail("staircase", "only a staircase block takes [block.staircase]");
    if (b.procedure != Procedure::Quest && r.has("quest")) r.fail("quest", "only a quest block takes [block.quest]");
    if (b.procedure == Procedure::MagnitudeEstimation && b.intervals != 1)
        r.fail("intervals", "magnitude estimation presents one interval and asks for a number: expected intervals = 1");
    if (b.procedure != Procedure::MagnitudeEstimation && b.intervals != 2)
        r.fail("intervals", std::string("a ") + to_string(b.procedure) +
                                " block asks which of two intervals was stiffer: expected intervals = 2 "
                                "(for one interval and a number, use procedure = \"magnitude-estimation\")");
}

Block read_block(TableReader& r) {
    Block b;
    b.name = r.string("name").value_or("");
    // it names a trials.csv field and a figure file: letters, digits, '-' and '_'
    if (b.name.empty() || b.name.size() > 64 ||
        b.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_") != std::string::npos)
        r.fail("name", "expected 1 to 64 letters, digits, '-' or '_' (it names the block in trials.csv and its figure)");
    b.practice = r.boolean("practice").value_or(false);
    const std::string procedure = r.string("procedure").value_or("constant-stimuli");
    bool known = false;
    for (Procedure p : {Procedure::ConstantStimuli, Procedure::Staircase, Procedure::Quest, Procedure::MagnitudeEstimation})
        if (procedure == to_string(p)) {
            b.procedure = p;
            known = true;
        }
    if (!known) r.fail("procedure", "expected constant-stimuli, staircase, quest or magnitude-estimation");
    if (const auto v = r.string("order")) {
        try {
            b.order = parse_order(*v);
        } catch (const std::invalid_argument&) {
            r.fail("order", "expected sequential, random or fullRandom");
        }
    }
    b.repeats = static_cast<int>(r.require_range("repeats", r.integer("repeats").value_or(1), 1, 10000));
    b.break_every = static_cast<int>(r.require_range("break_every", r.integer("break_every").value_or(0), 0, 100000));
    const int default_intervals = b.procedure == Procedure::MagnitudeEstimation ? 1 : 2;
    b.intervals = static_cast<int>(r.require_range("intervals", r.integer("intervals").value_or(default_intervals), 1, 2));
    read_factors(b, r);
    read_reference(b, r);
    check_procedure_shape(b, r);
    if (is_adaptive(b.procedure)) {
        b.adaptive_parameter = r.string("parameter").value_or("");
        const ParameterInfo& p = parameter_or_fail(r, "parameter", b.adaptive_parameter);
        if (p.text) r.fail("parameter", std::string("a ") + to_string(b.procedure) + " steps a number: coupling cannot be its parameter");
        if (p.integer)  // a level between two integers would be presented rounded but logged as stepped
            r.fail("parameter", std::string("a ") + to_string(b.procedure) + " steps a continuous level: '" +
                                    b.adaptive_parameter + "' takes whole numbers (use constant stimuli)");
        if (b.procedure == Procedure::Staircase) {
            b.staircase = read_staircase(r, p);
        } else {
            const std::optional<double> ref = reference_value(b, b.adaptive_parameter);
            if (!ref) r.fail("reference", "two intervals: the reference needs a value for '" + b.adaptive_parameter + "'");
            b.quest = read_quest(r, p, *ref);
        }
    }
    if (b.intervals == 2) {
        // the reference gives a value to every parameter the comparison varies
        auto has_reference = [&](const std::string& name) {
            for (const auto& [k, v] : b.reference)
                if (k == name) return true;
            return false;
        };
        for (const auto& [name, levels] : b.factors)
            if (!has_reference(name)) r.fail("reference", "two intervals: the reference needs a value for '" + name + "'");
        if (is_adaptive(b.procedure) && !has_reference(b.adaptive_parameter))
            r.fail("reference", "two intervals: the reference needs a value for '" + b.adaptive_parameter + "'");
    } else if (!b.reference.empty()) {
        r.fail("reference", "only a two-interval block (intervals = 2) has a reference");
    }
    r.finish();
    return b;
}

}  // namespace

const std::vector<ParameterInfo>& parameters() {
    static const std::vector<ParameterInfo> table{
        {"stiffness", "(OP shape-matching stiffness)", 0.0, 1.0, false, false},
        {"k_f", "N/m", 1.0, 100000.0, false, false},
        {"k_c", "(haptic-constraint stiffness)", 0.0, 1.0, false, false},
        {"b_f", "N s/m", 0.0, 1000.0, false, false},
        {"iterations", "(projection iterations n_s)", 1.0, 1000.0, true, false},
        {"coupling", "(a coupling key)", 0.0, 0.0, false, true},
    };
    return table;
}

const ParameterInfo* find_parameter(const std::string& key) {
    for (const ParameterInfo& p : parameters())
        if (key == p.key) return &p;
    return nullptr;
}

std::string setting_text(const Setting& s) {
    std::string out;
    for (const auto& [k, v] : s) out += (out.empty() ? "" : ", ") + k + " " + v.str();
    return out;
}

std::string Level::str() const {
    if (!text.empty()) return text;
    std::ostringstream s;
    s << number;
    return s.str();
}

const char* to_string(Procedure p) {
    switch (p) {
        case Procedure::ConstantStimuli: return "constant-stimuli";
        case Procedure::Staircase: return "staircase";
        case Procedure::Quest: return "quest";
        case Procedure::MagnitudeEstimation: return "magnitude-estimation";
    }
    return "?";
}

std::vector<Setting> Block::conditions() const {
    std::vector<Setting> out{Setting{}};
    for (const auto& [name, levels] : factors) {
        std::vector<Setting> next;
        for (const Setting& s : out)
            for (const Level& l : levels) {
                Setting t = s;
                t.emplace_back(name, l);
                next.push_back(std::move(t));
            }
        out = std::move(next);
    }
    return out;
}

Protocol load_protocol_text(std::string_view text, const std::string& path) {
    const toml::table doc = parse_toml_text(text, path);
    TableReader root(doc, "", path);
    Protocol p;
    p.path = path;
    p.hash = fnv1a64(text);
    const toml::table* study = root.table("study");
    if (!study) root.fail("study", "a protocol needs a [study] table");
    TableReader s(*study, "study", path);
    p.id = s.string("id").value_or("");
    if (p.id.empty() || p.id.find_first_of("/\\ \t") != std::string::npos)
        s.fail("id", "expected a non-empty name without slashes or spaces (it names the data folder)");
    p.version = static_cast<int>(s.require_range("version", s.integer("version").value_or(1), 1, 1000000));
    p.description = s.string("description").value_or("");
    p.scene = s.string("scene").value_or("bunny");
    if (p.scene.find(".toml") != std::string::npos && std::filesystem::path(p.scene).is_relative())
        p.scene = (std::filesystem::path(path).parent_path() / p.scene).lexically_normal().string();
    p.coupling = s.string("coupling").value_or("constraint");
    if (p.coupling != "force" && p.coupling != "constraint" && p.coupling != "xpbd")
        s.fail("coupling", "expected force, constraint or xpbd");
    const std::string cb = s.string("counterbalance").value_or("none");
    if (cb == "latin-square")
        p.latin_square = true;
    else if (cb != "none")
        s.fail("counterbalance", "expected latin-square or none");
    s.finish();
    const std::vector<const toml::table*> blocks = root.tables("block");
    if (blocks.empty()) root.fail("block", "a protocol needs at least one [[block]]");
    for (std::size_t k = 0; k < blocks.size(); ++k) {
        TableReader br(*blocks[k], "block[" + std::to_string(k) + "]", path);
        p.blocks.push_back(read_block(br));
        for (std::size_t j = 0; j < k; ++j)
            if (p.blocks[j].name == p.blocks[k].name) br.fail("name", "'" + p.blocks[k].name + "' names two blocks");
    }
    root.finish();
    return p;
}

Protocol load_protocol(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SceneError("cannot read protocol '" + path + "'");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return load_protocol_text(text, path);
}

}  // namespace oph::trials
