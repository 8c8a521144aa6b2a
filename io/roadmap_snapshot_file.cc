#include "pto/io/roadmap_snapshot_file.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#include "pto/core/base/errors.h"
#include "pto/core/base/limits.h"

namespace pto::io {
namespace {

// The file is little-endian: values are copied as they are in memory.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "roadmap files assume a little-endian host");

constexpr std::size_t kMagicBytes = sizeof(kRoadmapFileMagic) - 1;
constexpr char kField[] = "roadmap_file";

std::uint64_t fnv1a(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::size_t wordsOf(int hypotheses) { return static_cast<std::size_t>((hypotheses + 63) / 64); }

class Writer {
 public:
  template <typename T>
  void put(T value) {
    static_assert(std::is_arithmetic_v<T>);
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    out_.append(raw, sizeof(T));
  }
  void string(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    out_ += s;
  }
  void set(const core::HypothesisSet& s) {
    for (int w = 0; w < s.wordCount(); ++w) put(s.words()[w]);
  }
  void doubles(const std::vector<double>& values) {
    for (const double v : values) put(v);
  }
  void floats(const std::vector<float>& values) {
    put(static_cast<std::uint64_t>(values.size()));
    for (const float v : values) put(v);
  }
  std::string finish() {
    put(fnv1a(out_));
    return std::move(out_);
  }

 private:
  std::string out_;
};

/// A field's name, made into a string only when a read fails (a file has millions of fields):
/// `name`, then `[index]` when set, then `member`.
struct Field {
  Field(const char* n) : name(n) {}  // NOLINT: implicit, for plain names
  Field(const char* n, std::size_t i, const char* m = "") : name(n), index(i), member(m) {}
  [[nodiscard]] std::string str() const {
    std::string s = name;
    if (index != kNone) s += "[" + std::to_string(index) + "]";
    return s + member;
  }
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  const char* name;
  std::size_t index = kNone;
  const char* member = "";
};

/// Bounds-checked reads; every failure names the field.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}

  [[noreturn]] static void fail(const Field& field, const std::string& message) {
    const std::string name = field.str();
    throw core::InvalidInputError(std::string(kField) + (name.empty() ? "" : "." + name), message);
  }
  template <typename T>
  T get(const Field& field) {
    if (bytes_.size() - pos_ < sizeof(T)) fail(field, "the file ends early (truncated)");
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  /// A count of elements of at least `min_bytes` each that the bytes left can hold.
  std::size_t count(const Field& field, std::size_t min_bytes) {
    const auto n = get<std::uint64_t>(field);
    if (n > (bytes_.size() - pos_) / min_bytes) {
      fail(field, "count " + std::to_string(n) + " exceeds what the file holds (truncated)");
    }
    return static_cast<std::size_t>(n);
  }
  std::string string(const Field& field) {
    const auto n = get<std::uint32_t>(field);
    if (n > kMaxRoadmapFileString) {
      fail(field, "must be at most " + std::to_string(kMaxRoadmapFileString) + " bytes");
    }
    if (n > bytes_.size() - pos_) fail(field, "the file ends early (truncated)");
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  core::HypothesisSet set(const Field& field, int hypotheses) {
    std::vector<std::uint64_t> words(wordsOf(hypotheses));
    for (auto& w : words) w = get<std::uint64_t>(field);
    const int tail = hypotheses % 64;
    if (tail != 0 && (words.back() >> tail) != 0) fail(field, "has bits past hypothesis_count");
    return core::HypothesisSet::fromWords(hypotheses, words.data());
  }
  core::Configuration configuration(const Field& field, int dimension) {
    core::Configuration q(static_cast<std::size_t>(dimension));
    for (double& v : q) {
      v = get<double>(field);
      if (!std::isfinite(v)) fail(field, "must be finite");
    }
    return q;
  }
  std::vector<float> floats(const Field& field) {
    std::vector<float> values(count(field, sizeof(float)));
    for (float& v : values) v = get<float>(field);
    return values;
  }
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] std::size_t left() const { return bytes_.size() - pos_; }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

RoadmapFileHeader readHeader(Reader& r) {
  for (std::size_t i = 0; i < kMagicBytes; ++i) {
    if (r.get<char>("magic") != kRoadmapFileMagic[i]) Reader::fail("magic", "not a roadmap file");
  }
  const auto format = r.get<std::uint32_t>("format");
  if (format != kRoadmapFileFormat) {
    Reader::fail("format", "format " + std::to_string(format) + " is not the supported " +
                               std::to_string(kRoadmapFileFormat));
  }
  RoadmapFileHeader h;
  h.build = r.string("build");
  h.key = r.string("key");
  h.scene_digest = r.string("scene_digest");
  return h;
}

void readShape(Reader& r, core::RoadmapSnapshot& s) {
  s.hypothesis_count = r.get<std::int32_t>("hypothesis_count");
  if (s.hypothesis_count < 1 ||
      s.hypothesis_count > static_cast<int>(core::limits::kMaxGeneratedHypotheses)) {
    Reader::fail("hypothesis_count", "must be in [1, " +
                                         std::to_string(core::limits::kMaxGeneratedHypotheses) +
                                         "], got " + std::to_string(s.hypothesis_count));
  }
  s.dimension = r.get<std::int32_t>("dimension");
  if (s.dimension < 1 || s.dimension > kMaxRoadmapFileDimension) {
    Reader::fail("dimension", "must be in [1, " + std::to_string(kMaxRoadmapFileDimension) +
                                  "], got " + std::to_string(s.dimension));
  }
  s.symmetric = r.get<std::uint8_t>("symmetric") != 0;
  s.collision_precision = r.get<double>("collision_precision");
}

void readPartitions(Reader& r, core::RoadmapSnapshot& s) {
  const std::size_t set_bytes = wordsOf(s.hypothesis_count) * 8;
  const std::size_t masks = r.count("masks", set_bytes);
  for (std::size_t m = 0; m < masks; ++m) s.masks.push_back(r.set({"masks", m}, s.hypothesis_count));
  const std::size_t partitions = r.count("partitions", 8);
  s.partitions.resize(partitions);
  for (std::size_t p = 0; p < partitions; ++p) {
    s.partitions[p].resize(r.count({"partitions", p}, set_bytes + 8));
    for (core::OutcomeClass& c : s.partitions[p]) {
      c.hypotheses = r.set({"partitions", p}, s.hypothesis_count);
      const Field seen{"partitions", p, ".seen"};
      c.seen.resize(r.count(seen, 8));
      for (auto& [object, state] : c.seen) {
        object = r.get<std::int32_t>(seen);
        state = r.get<std::int32_t>(seen);
        if (object < 0 || state < 0) Reader::fail(seen, "must not be negative");
      }
    }
  }
}

void readVertices(Reader& r, core::RoadmapSnapshot& s) {
  const std::size_t set_bytes = wordsOf(s.hypothesis_count) * 8;
  const std::size_t min_bytes = static_cast<std::size_t>(s.dimension) * 8 + 2 * set_bytes + 24;
  s.vertices.resize(r.count("vertices", min_bytes));
  for (std::size_t i = 0; i < s.vertices.size(); ++i) {
    core::RoadmapSnapshot::Vertex& v = s.vertices[i];
    v.configuration = r.configuration({"vertices", i, ".configuration"}, s.dimension);
    v.valid = r.set({"vertices", i, ".valid"}, s.hypothesis_count);
    v.goal = r.set({"vertices", i, ".goal"}, s.hypothesis_count);
    v.partition = r.get<std::int32_t>({"vertices", i, ".partition"});
    if (v.partition < -1 || v.partition >= static_cast<int>(s.partitions.size())) {
      Reader::fail({"vertices", i, ".partition"}, "must be -1 or an index of partitions");
    }
    v.clearance.static_distance = r.get<float>({"vertices", i, ".clearance"});
    v.clearance.solids = r.floats({"vertices", i, ".clearance.solids"});
    v.clearance.parts = r.floats({"vertices", i, ".clearance.parts"});
  }
}

void readEdges(Reader& r, core::RoadmapSnapshot& s) {
  s.edges.resize(r.count("edges", 21));
  const auto vertices = static_cast<int>(s.vertices.size());
  for (std::size_t i = 0; i < s.edges.size(); ++i) {
    const Field edge{"edges", i};
    core::RoadmapSnapshot::Edge& e = s.edges[i];
    e.from = r.get<std::int32_t>(edge);
    e.to = r.get<std::int32_t>(edge);
    e.cost = r.get<double>(edge);
    e.mask = r.get<std::int32_t>(edge);
    e.checked = r.get<std::uint8_t>(edge) != 0;
    if (e.from < 0 || e.from >= vertices) Reader::fail({"edges", i, ".from"}, "must index a vertex");
    if (e.to < 0 || e.to >= vertices || e.to == e.from) {
      Reader::fail({"edges", i, ".to"}, "must index a vertex other than from");
    }
    if (!std::isfinite(e.cost) || e.cost < 0.0) {
      Reader::fail({"edges", i, ".cost"}, "must be finite, >= 0");
    }
    if (e.mask < 0 || e.mask >= static_cast<int>(s.masks.size())) {
      Reader::fail({"edges", i, ".mask"}, "must index a mask");
    }
  }
}

void readTreeVertices(Reader& r, core::RoadmapSnapshot& s) {
  s.tree_vertices.resize(r.count("tree_vertices", 4));
  for (std::size_t i = 0; i < s.tree_vertices.size(); ++i) {
    const int v = r.get<std::int32_t>(Field{"tree_vertices", i});
    const int before = i == 0 ? -1 : s.tree_vertices[i - 1];
    if (v <= before || v >= static_cast<int>(s.vertices.size())) {
      Reader::fail({"tree_vertices", i}, "must index a vertex, in increasing order");
    }
    s.tree_vertices[i] = v;
  }
}

}  // namespace

std::string encodeRoadmapFile(const RoadmapFileHeader& header, const core::RoadmapSnapshot& s,
                              const std::vector<core::Configuration>& extra) {
  Writer w;
  for (std::size_t i = 0; i < kMagicBytes; ++i) w.put(kRoadmapFileMagic[i]);
  w.put(kRoadmapFileFormat);
  w.string(header.build);
  w.string(header.key);
  w.string(header.scene_digest);
  w.put(static_cast<std::int32_t>(s.hypothesis_count));
  w.put(static_cast<std::int32_t>(s.dimension));
  w.put(static_cast<std::uint8_t>(s.symmetric ? 1 : 0));
  w.put(s.collision_precision);
  w.put(static_cast<std::uint64_t>(s.masks.size()));
  for (const auto& m : s.masks) w.set(m);
  w.put(static_cast<std::uint64_t>(s.partitions.size()));
  for (const auto& p : s.partitions) {
    w.put(static_cast<std::uint64_t>(p.size()));
    for (const core::OutcomeClass& c : p) {
      w.set(c.hypotheses);
      w.put(static_cast<std::uint64_t>(c.seen.size()));
      for (const auto& [object, state] : c.seen) {
        w.put(static_cast<std::int32_t>(object));
        w.put(static_cast<std::int32_t>(state));
      }
    }
  }
  w.put(static_cast<std::uint64_t>(s.vertices.size()));
  for (const core::RoadmapSnapshot::Vertex& v : s.vertices) {
    w.doubles(v.configuration);
    w.set(v.valid);
    w.set(v.goal);
    w.put(static_cast<std::int32_t>(v.partition));
    w.put(v.clearance.static_distance);
    w.floats(v.clearance.solids);
    w.floats(v.clearance.parts);
  }
  w.put(static_cast<std::uint64_t>(s.edges.size()));
  for (const core::RoadmapSnapshot::Edge& e : s.edges) {
    w.put(static_cast<std::int32_t>(e.from));
    w.put(static_cast<std::int32_t>(e.to));
    w.put(e.cost);
    w.put(static_cast<std::int32_t>(e.mask));
    w.put(static_cast<std::uint8_t>(e.checked ? 1 : 0));
  }
  w.put(static_cast<std::uint64_t>(s.tree_vertices.size()));
  for (const int v : s.tree_vertices) w.put(static_cast<std::int32_t>(v));
  w.put(static_cast<std::uint64_t>(extra.size()));
  for (const core::Configuration& q : extra) w.doubles(q);
  return w.finish();
}

RoadmapFileHeader decodeRoadmapFileHeader(std::string_view prefix) {
  Reader r(prefix);
  return readHeader(r);
}

RoadmapFile decodeRoadmapFile(std::string_view bytes) {
  // The checksum first: a torn or bit-flipped file is refused before any of it is believed.
  if (bytes.size() < kMagicBytes + 4 + 8) Reader::fail("", "too short for a roadmap file");
  const std::string_view body = bytes.substr(0, bytes.size() - 8);
  std::uint64_t checksum = 0;
  std::memcpy(&checksum, bytes.data() + body.size(), 8);
  Reader r(body);
  RoadmapFile file;
  file.header = readHeader(r);
  if (checksum != fnv1a(body)) Reader::fail("checksum", "does not match the content (corrupt)");
  core::RoadmapSnapshot& s = file.snapshot;
  readShape(r, s);
  readPartitions(r, s);
  readVertices(r, s);
  readEdges(r, s);
  readTreeVertices(r, s);
  file.extra.resize(r.count("extra", static_cast<std::size_t>(s.dimension) * 8));
  for (std::size_t i = 0; i < file.extra.size(); ++i) {
    file.extra[i] = r.configuration({"extra", i}, s.dimension);
  }
  if (r.left() != 0) Reader::fail("checksum", "unexpected bytes before it");
  return file;
}

}  // namespace pto::io
