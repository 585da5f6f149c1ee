// libFuzzer: the session journal on arbitrary bytes. Reading it either fails with a message or
// gives entries that reopening replays into a session with finite poses; nothing crashes.
// Inputs whose first byte is 0x01 are instead (the rest of them) spliced, as damaged middle lines,
// between the intact captures of a real journal: every intact line must then be read, each damaged
// one counted, and reopening must keep the original file and recover exactly those poses.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/capture/journal.hpp"
#include "core/capture/session.hpp"
#include "tests/fuzz/memory_file.hpp"

namespace {

void readAnything(const std::string& text) {
  const int fd = icocal::fuzz::memoryFile("fuzz_journal", text.data(), text.size());
  const std::string path = icocal::fuzz::pathOf(fd);
  const auto contents = icocal::Journal::read(path);
  if (!contents) {
    if (contents.error().message.empty()) std::abort();
  } else if (contents->damaged_lines == 0) {
    // Reopening appends to the file (cutting a truncated last line): the memfd takes that.
    // (A damaged file is rewritten beside itself, which a memfd cannot: see damagedMiddle.)
    auto session = icocal::Session::reopen(path);
    if (!session) {
      if (session.error().message.empty()) std::abort();
    } else {
      const icocal::SessionSnapshot snapshot = session->snapshot();
      if (snapshot.poses.size() > contents->entries.size()) std::abort();
      for (const icocal::PoseReport& pose : snapshot.poses)
        if (!pose.observation.mean.allFinite()) std::abort();
    }
  }
  ::close(fd);
}

// A journal of `captures` poses (targets 0, 1, ...) as text: header line, then one line each.
std::string goodJournal(int captures, std::string* header, std::vector<std::string>* lines) {
  static const std::string dir = [] {
    char tmpl[] = "/tmp/fuzz_journal_XXXXXX";
    if (!::mkdtemp(tmpl)) std::abort();
    return std::string(tmpl);
  }();
  const std::string path = dir + "/good.jsonl";
  ::unlink(path.c_str());
  {
    auto journal = icocal::Journal::create(path, icocal::SensorIdentity{}, {});
    if (!journal) std::abort();
    for (int k = 0; k < captures; ++k) {
      icocal::JournalEntry e;
      e.observation.mean = icocal::Vec3(0.1 * k, 0.2, 0.9);
      e.observation.samples = 40;
      e.observation.target = k;
      if (!(*journal)->write(e)) std::abort();
    }
  }
  std::string text;
  {
    FILE* f = std::fopen(path.c_str(), "rb");
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
  }
  std::size_t pos = 0;
  for (bool first = true; pos < text.size(); first = false) {
    const std::size_t nl = text.find('\n', pos);
    (first ? *header : lines->emplace_back()) = text.substr(pos, nl + 1 - pos);
    pos = nl + 1;
  }
  ::unlink(path.c_str());
  return dir;
}

// The fuzz bytes, split at '\n' into damaged lines, go in after intact capture 1 and 2.
void damagedMiddle(const std::uint8_t* data, std::size_t size) {
  std::string header;
  std::vector<std::string> good;
  const std::string dir = goodJournal(3, &header, &good);
  std::string damaged(reinterpret_cast<const char*>(data), size);
  if (!damaged.empty() && damaged.back() != '\n') damaged += '\n';
  const std::string text = header + good[0] + damaged + good[1] + damaged + good[2];
  const std::string path = dir + "/damaged.jsonl";
  {
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(text.data(), 1, text.size(), f) != text.size()) std::abort();
    std::fclose(f);
  }
  const auto contents = icocal::Journal::read(path);
  if (!contents) std::abort();  // the header is intact: never refused
  // Each fuzz line either reads as an entry or is counted as damaged; the intact ones read.
  std::size_t fuzz_lines = 0;
  for (std::size_t at = 0; at < damaged.size(); at = damaged.find('\n', at) + 1)
    if (damaged[at] != '\n') ++fuzz_lines;
  if (contents->entries.size() + contents->damaged_lines != 3 + 2 * fuzz_lines) std::abort();
  int captures_of_good = 0;
  for (const icocal::JournalEntry& e : contents->entries)
    if (e.op == icocal::JournalOp::kCapture && e.observation.samples == 40 &&
        e.observation.mean.y() == 0.2)
      ++captures_of_good;
  if (captures_of_good < 3) std::abort();

  auto session = icocal::Session::reopen(path);
  if (!session) std::abort();
  if (contents->damaged_lines > 0) {
    if (session->recoveryNote().empty()) std::abort();
    // The original is kept as it was.
    const std::string kept = path + ".damaged-1";
    FILE* f = std::fopen(kept.c_str(), "rb");
    if (!f) std::abort();
    std::string back;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) back.append(buf, n);
    std::fclose(f);
    if (back != text) std::abort();
    ::unlink(kept.c_str());
    // The rewritten file reads clean.
    const auto again = icocal::Journal::read(path);
    if (!again || again->damaged_lines != 0 || again->entries.size() != contents->entries.size())
      std::abort();
  }
  for (const icocal::Observation& o : session->observations())
    if (!o.mean.allFinite()) std::abort();
  ::unlink(path.c_str());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 0 && data[0] == 0x01) {
    damagedMiddle(data + 1, size - 1);
  } else {
    readAnything(std::string(reinterpret_cast<const char*>(data), size));
  }
  return 0;
}
