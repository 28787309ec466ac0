// CSV as fedrl reads and writes it: fields separated by commas; a field holding a comma, a quote
// or a line break is quoted, its quotes doubled (RFC 4180). Numbers are written as the shortest
// decimal that reads back to the same double. CsvTable reads an input file with a header naming
// its columns (the traces), with FILE:LINE:COLUMN messages.
#pragma once

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "engine/files.hpp"
#include "engine/input_error.hpp"

namespace fedrl {

struct CsvField {
  std::string text;
  int column = 1;  // of its first character in the line, from 1
};

// The fields of one line (quotes removed, doubled quotes undone).
std::vector<CsvField> split_csv(const std::string& line);
std::vector<std::string> split_csv_line(const std::string& line);  // their texts
// A field as written: quoted if it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s);
// Text from an input file as a message shows it: quoted, control bytes (CR, NUL, ...) and
// non-ASCII bytes written as \xNN, cut after `limit` bytes ("..." and the length follow).
std::string shown(const std::string& text, std::size_t limit = 40);
// A number in a CSV cell: the shortest decimal that reads back to the same double, "null" if
// not finite (as summary.json writes it).
std::string csv_number(double d);

// A CSV input file with a header: rows of fields, each with its line and column, checked against
// the header's columns (in any order). Blank lines and lines beginning with '#' are skipped, the
// blanks around a field are not part of it, and a UTF-8 byte order mark before the header is
// skipped. The file is read piece by piece (a line at most kMaxLine bytes): a file of any size
// costs the memory of its longest line. Text from the file in messages goes through shown().
class CsvTable {
 public:
  static constexpr std::size_t kMaxLine = 1 << 20;
  // Opens `path` (InputFile: `what` names it in messages).
  CsvTable(std::string path, const std::string& what, std::vector<std::string> columns)
      : path_(std::move(path)), file_(path_, what), columns_(std::move(columns)) {}

  // Reads the next row into `row`; false at the end. The first call reads the header too.
  bool next(std::vector<CsvField>& row) {
    std::vector<CsvField> f;
    while (read_line(f)) {
      if (!header_done_) {
        read_header(f);
        continue;
      }
      if (f.size() != columns_.size())
        fail(f.size() > columns_.size() ? f[columns_.size()].column : line_end_, "",
             fmt::format("{} fields (the header's columns)", columns_.size()),
             fmt::format("{} fields", f.size()));
      row.resize(columns_.size());
      for (std::size_t c = 0; c < columns_.size(); ++c) row[c] = f[order_[c]];
      return true;
    }
    if (!header_done_) {
      line_ = std::max(line_, 1);  // an empty file has a line 1, with nothing on it
      fail(1, "", "a header line naming the columns " + joined(), "an empty file");
    }
    return false;
  }

  int line() const { return line_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(int column, const std::string& name, const std::string& expected,
                         const std::string& found) const {
    throw InputError(fmt::format("{}:{}:{}: {}{}expected {}, found {}", path_, line_, column, name,
                                 name.empty() ? "" : ": ", expected, found));
  }
  // Column c (in the constructor's order) of a row.
  [[noreturn]] void fail(const std::vector<CsvField>& row, std::size_t c,
                         const std::string& expected, const std::string& found) const {
    fail(row[c].column, columns_[c], expected, found);
  }

  // Column c of the row as a number: a decimal floating-point literal, finite (one too small for
  // a double, as 1e-310, reads as the nearest double, as in C++ and TOML).
  double number(const std::vector<CsvField>& row, std::size_t c) const {
    const std::string& t = row[c].text;
    const bool chars = !t.empty() && t.find_first_not_of("0123456789+-.eE") == std::string::npos;
    char* end = nullptr;
    errno = 0;
    const double v = chars ? std::strtod(t.c_str(), &end) : 0.0;
    const bool overflow = errno == ERANGE && std::fabs(v) > 1.0;
    if (!chars || end != t.c_str() + t.size() || !std::isfinite(v) || overflow)
      fail(row, c, "a finite decimal number", shown(t));
    return v;
  }

 private:
  // The next line of the file (without its line break) into s; false at the end.
  bool next_line(std::string& s) {
    for (;;) {
      const std::size_t nl = buf_.find('\n', pos_);
      if (nl != std::string::npos || eof_) {
        if (nl == std::string::npos && pos_ >= buf_.size()) return false;
        const std::size_t end = nl == std::string::npos ? buf_.size() : nl;
        ++line_;
        if (end - pos_ > kMaxLine) fail(1, "", "lines of at most 1048576 bytes", "a longer one");
        s.assign(buf_, pos_, end - pos_);
        pos_ = end + 1;
        return true;
      }
      if (buf_.size() - pos_ > kMaxLine) {
        ++line_;
        fail(1, "", "lines of at most 1048576 bytes", "a longer one");
      }
      buf_.erase(0, pos_);
      pos_ = 0;
      const std::size_t have = buf_.size();
      buf_.resize(have + (1 << 16));
      const std::size_t n = file_.read(buf_.data() + have, 1 << 16);
      buf_.resize(have + n);
      eof_ = n == 0;
    }
  }

  bool read_line(std::vector<CsvField>& f) {
    std::string s;
    while (next_line(s)) {
      if (!s.empty() && s.back() == '\r') s.pop_back();
      if (line_ == 1 && s.rfind("\xEF\xBB\xBF", 0) == 0) s.erase(0, 3);  // a byte order mark
      const std::size_t first = s.find_first_not_of(" \t");
      if (first == std::string::npos || s[first] == '#') continue;
      f = split_csv(s);
      for (CsvField& x : f) {  // surrounding blanks are not part of a field
        const std::size_t lead = x.text.find_first_not_of(" \t");
        if (lead == std::string::npos) {
          x.text.clear();
          continue;
        }
        x.text = x.text.substr(lead, x.text.find_last_not_of(" \t") - lead + 1);
        x.column += static_cast<int>(lead);
      }
      line_end_ = static_cast<int>(s.size()) + 1;
      return true;
    }
    return false;
  }

  void read_header(const std::vector<CsvField>& f) {
    header_done_ = true;
    order_.assign(columns_.size(), f.size());
    for (std::size_t j = 0; j < f.size(); ++j) {
      const auto it = std::find(columns_.begin(), columns_.end(), f[j].text);
      if (it == columns_.end())
        fail(f[j].column, "", "a header of the columns " + joined(),
             "the column " + shown(f[j].text));
      const auto c = static_cast<std::size_t>(it - columns_.begin());
      if (order_[c] != f.size())
        fail(f[j].column, "", "a header naming each column once",
             "the column " + shown(f[j].text) + " twice");
      order_[c] = j;
    }
    for (std::size_t c = 0; c < columns_.size(); ++c)
      if (order_[c] == f.size())
        fail(1, "", "a header of the columns " + joined(), "no column \"" + columns_[c] + "\"");
  }

  std::string joined() const {
    std::string s;
    for (const auto& c : columns_) {
      if (!s.empty()) s += ", ";
      s += c;
    }
    return s;
  }

  std::string path_;
  InputFile file_;
  std::string buf_;  // what is read of the file and not yet taken, from pos_
  std::size_t pos_ = 0;
  bool eof_ = false;
  std::vector<std::string> columns_;
  std::vector<std::size_t> order_;  // column c is field order_[c] of a row
  int line_ = 0, line_end_ = 1;
  bool header_done_ = false;
};

}  // namespace fedrl
