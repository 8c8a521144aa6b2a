#pragma once

// The file format of a persisted roadmap (the server's roadmap cache keeps one per cache entry in
// its data directory; server/roadmap_store.h): a core::RoadmapSnapshot, the configurations other
// jobs added to the entry after it (RoadmapCache's merged vertices), and what the entry depends
// on, so that a file is used only for the same scene version, roadmap options and server build.
//
// Layout (little-endian; strings are a u32 length and bytes; sets are a hypothesis set's words):
//   "PTOROADM"                          8 bytes, kRoadmapFileMagic
//   u32 format                          kRoadmapFileFormat
//   string build, key, scene_digest     RoadmapFileHeader, each at most kMaxRoadmapFileString bytes
//   i32 hypothesis_count, i32 dimension, u8 symmetric, f64 collision_precision
//   u64 masks,      each: set
//   u64 partitions, each: u64 classes, each: set, u64 seen, each: i32 object, i32 state
//   u64 vertices,   each: dimension f64, set valid, set goal, i32 partition,
//                         f32 static_distance, u64 n + n f32 solids, u64 n + n f32 parts
//   u64 edges,      each: i32 from, i32 to, f64 cost, i32 mask, u8 checked
//   u64 tree_vertices, each: i32 vertex (increasing)        (format 2)
//   u64 extra,      each: dimension f64
//   u64 checksum                        FNV-1a 64 of every byte before it
// Decoding checks the magic, the format, every count against the bytes left (no allocation
// beyond the file's size), every index (an edge's ends and mask, a vertex's partition), values
// (finite configurations and costs, clear bits past hypothesis_count, tree vertices increasing
// indices of vertices), the checksum and that
// nothing follows it; anything else throws core::InvalidInputError naming the field
// ("roadmap_file.edges[3].to: ..."), never reads out of bounds.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "pto/core/planning/roadmap_snapshot.h"
#include "pto/core/world/configuration.h"

namespace pto::io {

inline constexpr char kRoadmapFileMagic[] = "PTOROADM";  // 8 bytes, without the NUL
inline constexpr std::uint32_t kRoadmapFileFormat = 2;  // 2: tree_vertices
inline constexpr std::size_t kMaxRoadmapFileString = std::size_t{1} << 20;
/// Configurations of more coordinates than this are refused (the arm has 10).
inline constexpr int kMaxRoadmapFileDimension = 64;

/// What a roadmap file's entry depends on besides its content.
struct RoadmapFileHeader {
  std::string build;         ///< the build that wrote it (the server's version)
  std::string key;           ///< the cache key: scene id, version, roadmap options
  std::string scene_digest;  ///< SHA-256 of the scene version (lower-case hex)
};

struct RoadmapFile {
  RoadmapFileHeader header;
  core::RoadmapSnapshot snapshot;
  std::vector<core::Configuration> extra;  ///< each of snapshot.dimension coordinates
};

/// The bytes of a roadmap file. `extra` configurations must have snapshot.dimension coordinates.
[[nodiscard]] std::string encodeRoadmapFile(const RoadmapFileHeader& header,
                                            const core::RoadmapSnapshot& snapshot,
                                            const std::vector<core::Configuration>& extra);
/// The file in `bytes`, checked (above). Throws core::InvalidInputError.
[[nodiscard]] RoadmapFile decodeRoadmapFile(std::string_view bytes);
/// The header alone, from the file's first bytes (no checksum: it covers the whole file).
/// Throws core::InvalidInputError when `prefix` holds no well-formed header.
[[nodiscard]] RoadmapFileHeader decodeRoadmapFileHeader(std::string_view prefix);

}  // namespace pto::io
