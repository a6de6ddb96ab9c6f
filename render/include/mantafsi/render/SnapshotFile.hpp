#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <vector>

#include "mantafsi/snapshot/Snapshot.hpp"

namespace mantafsi::render {

/// Current version of the snapshot file format.
inline constexpr std::uint32_t kSnapshotFormatVersion = 1;

/// Largest number of array elements (values, not bytes) one snapshot file may declare: a named
/// limit so a corrupt or hostile header cannot make the reader allocate without bound.
inline constexpr std::uint64_t kMaxSnapshotElements = std::uint64_t{1} << 28;

/// Writes a snapshot in the mantafsi snapshot format (".mfsnap"), version 1.
///
/// All numbers little-endian; f64 = IEEE-754 double, i32/u32/u64/i64 = two's-complement or
/// unsigned integers. Layout, in order:
///   header     8 bytes magic "MFSNAP\r\n", u32 version (= 1), u32 flags (bit 0: symmetricAboutY0,
///              bit 1: a grid follows), f64 time [s], i64 step, u32 name length L, L bytes of
///              caseName (UTF-8);
///   surface    u64 nodes N, u64 panels P, u64 cp count (0 or P), u64 displacement count (0 or N);
///              f64[3N] node positions [m], i32[4P] panel node indices, f64[] cp [-],
///              f64[3·count] displacement [m];
///   particles  u64 particles M, u64 vorticity-magnitude count (0 or M); f64[3M] positions [m],
///              f64[3M] strengths α [m³/s], f64[M] core radii [m], f64[] |ω| [1/s];
///   grid       (only with flag bit 1) f64[3] origin [m], f64[3] spacing [m], i32[3] dims,
///              u64 q count (= point count), u64 vorticity count (0 or point count);
///              f64[] Q [1/s²], f64[3·count] vorticity [1/s];
///   trailer    4 bytes "END\n".
/// Vectors are stored x, y, z. Frame: inertial (x downstream, y span, z up).
void writeSnapshot(std::ostream& out, const snapshot::Snapshot& snapshot);

/// Reads a snapshot written by writeSnapshot; throws RenderError describing what is wrong
/// (bad magic, unsupported version, truncated data, inconsistent counts, a count above
/// kMaxSnapshotElements, an index out of range).
snapshot::Snapshot readSnapshot(std::istream& in);

/// writeSnapshot to a file; throws RenderError naming the path when it cannot be written.
void writeSnapshotFile(const std::filesystem::path& path, const snapshot::Snapshot& snapshot);

/// readSnapshot from a file; throws RenderError naming the path.
snapshot::Snapshot readSnapshotFile(const std::filesystem::path& path);

}  // namespace mantafsi::render
