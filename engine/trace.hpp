// The trace sink: every traced event is folded into the run fingerprint; optionally the events
// are also kept as rows for an events.csv. A record is plain data: (time, kind, entity, a, b).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/fingerprint.hpp"
#include "engine/time.hpp"

namespace fedrl {

struct TraceRecord {
  Time time;
  std::uint32_t kind;  // an index into the kind names registered with the sink
  std::int32_t entity;
  std::int64_t a;
  std::int64_t b;
};

class TraceSink {
 public:
  // Registers a kind name and returns its index (idempotent for the same name).
  std::uint32_t kind(const std::string& name);
  const std::string& kind_name(std::uint32_t k) const { return kinds_[k]; }
  const std::vector<std::string>& kinds() const { return kinds_; }

  void record(Time t, std::uint32_t kind, std::int32_t entity, std::int64_t a = 0,
              std::int64_t b = 0) {
    fp_.add_i64(t);
    fp_.add_u64(kind);
    fp_.add_i64(entity);
    fp_.add_i64(a);
    fp_.add_i64(b);
    ++records_;
    if (keep_) rows_.push_back(TraceRecord{t, kind, entity, a, b});
  }
  // Keep the records in memory (for writing events.csv); off by default.
  void keep_records(bool on) { keep_ = on; }
  const std::vector<TraceRecord>& records() const { return rows_; }
  std::vector<TraceRecord> take_records() { return std::move(rows_); }
  std::uint64_t count() const { return records_; }
  Fingerprint& fingerprint() { return fp_; }
  const Fingerprint& fingerprint() const { return fp_; }

 private:
  std::vector<std::string> kinds_;
  Fingerprint fp_;
  std::vector<TraceRecord> rows_;
  std::uint64_t records_ = 0;
  bool keep_ = false;
};

}  // namespace fedrl
