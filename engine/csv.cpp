#include "engine/csv.hpp"

namespace fedrl {

std::vector<CsvField> split_csv(const std::string& line) {
  std::vector<CsvField> out;
  CsvField cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur.text += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur.text += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(std::move(cur));
      cur = CsvField{"", static_cast<int>(i) + 2};
    } else {
      cur.text += c;
    }
  }
  out.push_back(std::move(cur));
  return out;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  for (CsvField& f : split_csv(line)) out.push_back(std::move(f.text));
  return out;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += '"';
    o += c;
  }
  return o + "\"";
}

std::string shown(const std::string& text, std::size_t limit) {
  std::string o = "\"";
  for (std::size_t i = 0; i < text.size() && i < limit; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c >= 0x7f)
      o += fmt::format("\\x{:02x}", c);
    else
      o += static_cast<char>(c);
  }
  o += "\"";
  if (text.size() > limit) o += fmt::format("... ({} bytes)", text.size());
  return o;
}

std::string csv_number(double d) { return std::isfinite(d) ? fmt::format("{}", d) : "null"; }

}  // namespace fedrl
