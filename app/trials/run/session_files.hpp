// The files of one study session, written so that nothing is lost (docs/trials.md, "A
// session's files"): DIR/<study>/sub-<ID>/ses-<N>/ holds session.json (replaced whole:
// temporary file, fsync, rename), events.jsonl and trials.csv (append-only, one write and
// one fsync per line), and servo/ (one 1 kHz tick log per interval, with its sidecar).
// A line cut short by a crash is dropped when the file is opened again.
#pragma once

#include <string>
#include <vector>

namespace oph::trials {

/// DIR/<study>/sub-<participant>/ses-<session>.
std::string session_dir(const std::string& out_dir, const std::string& study, const std::string& participant, int session);

/// Writes `text` to `path` through PATH.tmp, fsync and rename (and fsyncs the directory).
/// std::runtime_error "cannot write PATH: REASON".
void write_file_atomically(const std::string& path, const std::string& text);

/// An append-only text file of whole lines. Opening keeps the complete lines already there
/// and truncates a last line without its newline (a write a crash cut short).
class LineFile {
public:
    /// Creates `path` if missing. std::runtime_error naming the path when it cannot.
    explicit LineFile(const std::string& path);
    ~LineFile();
    LineFile(const LineFile&) = delete;
    LineFile& operator=(const LineFile&) = delete;
    /// The complete lines found when it was opened (without their newlines).
    const std::vector<std::string>& existing() const { return existing_; }
    /// Appends `line` and a newline in one write, then fsyncs. std::runtime_error naming the
    /// file and the reason (a full disk) when either fails; the file is then cut back to
    /// where it was, so no partial line is left.
    void append(const std::string& line);

private:
    std::string path_;
    int fd_ = -1;
    std::vector<std::string> existing_;
};

/// Splits a CSV line at commas (the runner writes no quoted field with a comma in it).
std::vector<std::string> split_csv(const std::string& line);

}  // namespace oph::trials
