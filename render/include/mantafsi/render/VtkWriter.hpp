#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "mantafsi/snapshot/Snapshot.hpp"

/// VTK XML files for ParaView (ASCII data, readable by eye and by ParaView ≥ 5). Each writer
/// writes to a stream and never opens files; writeVtkFiles is the file-level convenience.
/// Data are written as stored: a symmetricAboutY0 snapshot gives its y ≥ 0 half (apply
/// ParaView's Reflect filter about y = 0 for the whole). Each dataset carries its simulated
/// time as field data "TimeValue" [s].
namespace mantafsi::render {

/// PolyData (.vtp) of the particles: one vertex per particle; point data "alpha" (3 comps,
/// m³/s), "core_radius" (m) and, when present, "vorticity_magnitude" (1/s).
void writeParticlesVtp(std::ostream& out, const snapshot::ParticleField& particles, double time);

/// UnstructuredGrid (.vtu) of the body surface: quads (VTK type 9) and triangles (type 5);
/// cell data "Cp" (-) and point data "displacement" (3 comps, m), each when present.
void writeSurfaceVtu(std::ostream& out, const snapshot::SurfaceField& surface, double time);

/// ImageData (.vti) of the sampled grid: point data "Q" (1/s²) and, when present,
/// "vorticity" (3 comps, 1/s).
void writeGridVti(std::ostream& out, const snapshot::GridField& grid, double time);

/// One dataset of a ParaView collection (.pvd).
struct PvdEntry {
    double time = 0.0;  ///< Simulated time, s.
    int part = 0;  ///< Part number (one per kind of dataset, e.g. 0 surface, 1 particles, 2 grid).
    std::string file;  ///< Path of the dataset, relative to the .pvd file.
};

/// A ParaView collection (.pvd) indexing datasets by time and part.
void writePvd(std::ostream& out, const std::vector<PvdEntry>& entries);

/// Writes "<stem>_surface.vtu", "<stem>_particles.vtp" and "<stem>_grid.vti" into directory
/// (each only when the snapshot has that data) and returns the PVD entries for them (parts
/// 0, 1, 2; files relative to directory). Throws RenderError naming a file it cannot write.
std::vector<PvdEntry> writeVtkFiles(const snapshot::Snapshot& snapshot,
                                    const std::filesystem::path& directory,
                                    const std::string& stem);

}  // namespace mantafsi::render
