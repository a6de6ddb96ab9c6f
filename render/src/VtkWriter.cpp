#include "mantafsi/render/VtkWriter.hpp"

#include <charconv>
#include <fstream>
#include <ostream>
#include <string_view>

#include "mantafsi/render/RenderError.hpp"

namespace mantafsi::render {

namespace {

// Shortest decimal form that reads back to the same double (std::to_chars), so files are
// exact and independent of stream state.
void number(std::ostream& out, double v) {
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    out.write(buf, res.ptr - buf);
}

void header(std::ostream& out, const char* type) {
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"" << type
        << "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
}

void timeField(std::ostream& out, double time) {
    out << "<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
           "format=\"ascii\">\n";
    number(out, time);
    out << "\n</DataArray>\n</FieldData>\n";
}

void scalarArray(std::ostream& out, std::string_view name, const std::vector<double>& v) {
    out << "<DataArray type=\"Float64\" Name=\"" << name << "\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < v.size(); ++i) {
        number(out, v[i]);
        out << ((i + 1) % 6 == 0 || i + 1 == v.size() ? '\n' : ' ');
    }
    out << "</DataArray>\n";
}

void vectorArray(std::ostream& out, std::string_view name, const std::vector<Vec3>& v) {
    out << "<DataArray type=\"Float64\"";
    if (!name.empty()) out << " Name=\"" << name << "\"";
    out << " NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const Vec3& x : v) {
        number(out, x.x);
        out << ' ';
        number(out, x.y);
        out << ' ';
        number(out, x.z);
        out << '\n';
    }
    out << "</DataArray>\n";
}

std::string escapeAttribute(std::string_view s) {
    std::string r;
    for (char c : s) {
        switch (c) {
            case '&':
                r += "&amp;";
                break;
            case '<':
                r += "&lt;";
                break;
            case '>':
                r += "&gt;";
                break;
            case '"':
                r += "&quot;";
                break;
            default:
                r += c;
        }
    }
    return r;
}

template <class Fn>
void writeFile(const std::filesystem::path& path, Fn&& fn) {
    std::ofstream out(path, std::ios::trunc);
    if (!out) {
        throw RenderError("cannot open VTK file '" + path.string() + "' for writing");
    }
    fn(out);
    out.flush();
    if (!out) {
        throw RenderError("cannot write VTK file '" + path.string() + "'");
    }
}

}  // namespace

void writeParticlesVtp(std::ostream& out, const snapshot::ParticleField& p, double time) {
    const std::size_t n = p.particleCount();
    if (p.alpha.size() != n || p.coreRadius.size() != n ||
        (!p.vorticityMagnitude.empty() && p.vorticityMagnitude.size() != n)) {
        throw RenderError(
            "particles: position, alpha, coreRadius (and vorticityMagnitude) must have equal "
            "length");
    }
    header(out, "PolyData");
    out << "<PolyData>\n";
    timeField(out, time);
    out << "<Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n
        << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
    out << "<PointData Scalars=\"core_radius\" Vectors=\"alpha\">\n";
    vectorArray(out, "alpha", p.alpha);
    scalarArray(out, "core_radius", p.coreRadius);
    if (!p.vorticityMagnitude.empty())
        scalarArray(out, "vorticity_magnitude", p.vorticityMagnitude);
    out << "</PointData>\n<Points>\n";
    vectorArray(out, "", p.position);
    out << "</Points>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" "
           "format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i)
        out << i << ((i + 1) % 12 == 0 || i + 1 == n ? '\n' : ' ');
    out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i)
        out << i + 1 << ((i + 1) % 12 == 0 || i + 1 == n ? '\n' : ' ');
    out << "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
}

void writeSurfaceVtu(std::ostream& out, const snapshot::SurfaceField& s, double time) {
    if ((!s.cp.empty() && s.cp.size() != s.panels.size()) ||
        (!s.displacement.empty() && s.displacement.size() != s.nodes.size())) {
        throw RenderError(
            "surface: cp needs one value per panel and displacement one vector per node");
    }
    header(out, "UnstructuredGrid");
    out << "<UnstructuredGrid>\n";
    timeField(out, time);
    out << "<Piece NumberOfPoints=\"" << s.nodes.size() << "\" NumberOfCells=\"" << s.panels.size()
        << "\">\n";
    out << "<PointData" << (s.displacement.empty() ? "" : " Vectors=\"displacement\"") << ">\n";
    if (!s.displacement.empty()) vectorArray(out, "displacement", s.displacement);
    out << "</PointData>\n<CellData" << (s.cp.empty() ? "" : " Scalars=\"Cp\"") << ">\n";
    if (!s.cp.empty()) scalarArray(out, "Cp", s.cp);
    out << "</CellData>\n<Points>\n";
    vectorArray(out, "", s.nodes);
    out << "</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" "
           "format=\"ascii\">\n";
    for (const auto& p : s.panels) {
        const int corners = snapshot::SurfaceField::isTriangle(p) ? 3 : 4;
        for (int c = 0; c < corners; ++c)
            out << p[c] << (c + 1 == corners ? '\n' : ' ');
    }
    out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    std::size_t offset = 0;
    for (const auto& p : s.panels) {
        offset += snapshot::SurfaceField::isTriangle(p) ? 3 : 4;
        out << offset << '\n';
    }
    out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (const auto& p : s.panels)
        out << (snapshot::SurfaceField::isTriangle(p) ? 5 : 9) << '\n';
    out << "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
}

void writeGridVti(std::ostream& out, const snapshot::GridField& g, double time) {
    if (g.q.size() != g.pointCount() ||
        (!g.vorticity.empty() && g.vorticity.size() != g.pointCount())) {
        throw RenderError("grid: q (and vorticity) must have one value per grid point");
    }
    header(out, "ImageData");
    std::string extent;
    for (int a = 0; a < 3; ++a)
        extent += (a ? " 0 " : "0 ") + std::to_string(std::max(0, g.dims[a] - 1));
    out << "<ImageData WholeExtent=\"" << extent << "\" Origin=\"";
    for (int a = 0; a < 3; ++a) {
        number(out, g.origin[a]);
        out << (a < 2 ? " " : "\" Spacing=\"");
    }
    for (int a = 0; a < 3; ++a) {
        number(out, g.spacing[a]);
        out << (a < 2 ? " " : "\">\n");
    }
    timeField(out, time);
    out << "<Piece Extent=\"" << extent << "\">\n<PointData Scalars=\"Q\""
        << (g.vorticity.empty() ? "" : " Vectors=\"vorticity\"") << ">\n";
    scalarArray(out, "Q", g.q);
    if (!g.vorticity.empty()) vectorArray(out, "vorticity", g.vorticity);
    out << "</PointData>\n<CellData>\n</CellData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
}

void writePvd(std::ostream& out, const std::vector<PvdEntry>& entries) {
    header(out, "Collection");
    out << "<Collection>\n";
    for (const PvdEntry& e : entries) {
        out << "<DataSet timestep=\"";
        number(out, e.time);
        out << "\" group=\"\" part=\"" << e.part << "\" file=\"" << escapeAttribute(e.file)
            << "\"/>\n";
    }
    out << "</Collection>\n</VTKFile>\n";
}

std::vector<PvdEntry> writeVtkFiles(const snapshot::Snapshot& s,
                                    const std::filesystem::path& directory,
                                    const std::string& stem) {
    std::vector<PvdEntry> entries;
    if (!s.surface.panels.empty()) {
        const std::string name = stem + "_surface.vtu";
        writeFile(directory / name,
                  [&](std::ostream& o) { writeSurfaceVtu(o, s.surface, s.time); });
        entries.push_back({s.time, 0, name});
    }
    if (s.particles.particleCount() > 0) {
        const std::string name = stem + "_particles.vtp";
        writeFile(directory / name,
                  [&](std::ostream& o) { writeParticlesVtp(o, s.particles, s.time); });
        entries.push_back({s.time, 1, name});
    }
    if (s.grid) {
        const std::string name = stem + "_grid.vti";
        writeFile(directory / name, [&](std::ostream& o) { writeGridVti(o, *s.grid, s.time); });
        entries.push_back({s.time, 2, name});
    }
    return entries;
}

}  // namespace mantafsi::render
