// capsim/io/checkpoint.hpp -- checkpoint files: the whole state of a run, restartable.
//
// Layout (little-endian):
//   bytes 0-7    magic "CAPSIMCK"
//   bytes 8-11   u32 format version (checkpoint_format_version)
//   bytes 12-15  u32 CRC-32 (zlib) of every byte from 16 to the end
//   then         i64 step, u32 scene hash, u32 length + capsim version text,
//                u64 length + scene text, u64 length + payload (the StateWriter archive of
//                Scheduler::save_state and the output writer's section)
// The reader checks, in this order, with a message for each: size, magic, version, checksum,
// every length against the bytes left, then (restore) the scene. The scene a checkpoint is
// tied to is checkpoint_scene_text(): the effective scene with the keys a restart may change
// (run.steps, run.threads, run.check_interval and the whole output section) set to fixed values.
#pragma once

#include <capsim/core/scene.hpp>
#include <capsim/io/state.hpp>

#include <cstdint>
#include <string>
#include <string_view>

namespace capsim::io {

// 2: the bounce_back coupling saves its breathing check (GrowthWatch) per compartment;
// 3: and the enclosed fluid's part of its mass ledger (mass_regions);
// 4: the outputs section records the CRC-32 of each appended file beside its length.
inline constexpr std::uint32_t checkpoint_format_version = 5;
inline constexpr char checkpoint_magic[8] = {'C', 'A', 'P', 'S', 'I', 'M', 'C', 'K'};

/// CRC-32 (zlib's crc32) of a byte string.
std::uint32_t crc32(std::string_view bytes);

/// The scene text a checkpoint must match (see the file comment) and its CRC-32.
std::string checkpoint_scene_text(const Scene& scene);
std::uint32_t scene_hash(const Scene& scene);

struct CheckpointFile {
  std::uint32_t version = 0;
  std::int64_t step = 0;
  std::uint32_t scene_hash = 0;
  std::string capsim_version;
  std::string scene_text;
  std::string_view payload; ///< points into the bytes given to decode_checkpoint
};

/// Builds the bytes of a checkpoint file.
std::string encode_checkpoint(const Scene& scene, std::int64_t step, std::string_view payload);
/// Parses and validates a checkpoint; throws CheckpointError naming `origin` and the problem.
/// verify_checksum = false only for the fuzzer (so that it reaches the parsers behind the CRC).
CheckpointFile decode_checkpoint(std::string_view bytes, const std::string& origin,
                                 bool verify_checksum = true);
/// Throws CheckpointError unless the checkpoint was written for this scene; the message quotes
/// the first line that differs.
void require_same_scene(const CheckpointFile& file, const Scene& scene, const std::string& origin);
/// For a new run started from a checkpoint (capsim run --from): throws CheckpointError unless
/// the scene has the same structure as the one the checkpoint was written for (fluid model
/// and box, bodies with their names, models and node counts, coupling, adhesion instances and
/// the bodies they join, the study's time compression), naming every difference. Other keys
/// may differ.
void require_compatible_scene(const CheckpointFile& file, const Scene& scene,
                              const Registry& registry, const std::string& origin);
/// Reads a whole file (IoError if it cannot be read).
std::string read_file(const std::string& path);

} // namespace capsim::io
