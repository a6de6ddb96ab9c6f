#include "mantafsi/render/SnapshotFile.hpp"

#include <bit>
#include <cstring>
#include <fstream>
#include <istream>
#include <iterator>
#include <ostream>
#include <string>

#include "mantafsi/render/RenderError.hpp"

namespace mantafsi::render {

static_assert(std::endian::native == std::endian::little,
              "the snapshot format is little-endian; this writer copies host bytes");

namespace {

constexpr char kMagic[8] = {'M', 'F', 'S', 'N', 'A', 'P', '\r', '\n'};
constexpr char kTrailer[4] = {'E', 'N', 'D', '\n'};
constexpr std::uint32_t kFlagSymmetric = 1u;
constexpr std::uint32_t kFlagGrid = 2u;

class Writer {
  public:
    explicit Writer(std::ostream& out) : out_(out) {}
    template <class T>
    void put(T v) {
        out_.write(reinterpret_cast<const char*>(&v), sizeof v);
    }
    void bytes(const void* p, std::size_t n) {
        out_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    }
    void vecs(const std::vector<Vec3>& v) {
        for (const Vec3& x : v) {
            put(x.x);
            put(x.y);
            put(x.z);
        }
    }
    void doubles(const std::vector<double>& v) { bytes(v.data(), v.size() * sizeof(double)); }

  private:
    std::ostream& out_;
};

class Reader {
  public:
    explicit Reader(std::vector<char> data) : data_(std::move(data)) {}
    void need(std::size_t n, const char* what) const {
        if (data_.size() - pos_ < n) {
            throw RenderError(std::string("snapshot file is truncated while reading ") + what);
        }
    }
    template <class T>
    T get(const char* what) {
        need(sizeof(T), what);
        T v;
        std::memcpy(&v, data_.data() + pos_, sizeof v);
        pos_ += sizeof v;
        return v;
    }
    std::uint64_t count(const char* what, std::uint64_t elementSize) {
        const auto n = get<std::uint64_t>(what);
        if (n > kMaxSnapshotElements) {
            throw RenderError(
                std::string("snapshot file declares ") + std::to_string(n) + " " + what +
                ", above the limit kMaxSnapshotElements = " + std::to_string(kMaxSnapshotElements));
        }
        need(static_cast<std::size_t>(n * elementSize), what);
        return n;
    }
    void bytes(void* p, std::size_t n, const char* what) {
        if (n == 0) {
            return;
        }
        need(n, what);
        std::memcpy(p, data_.data() + pos_, n);
        pos_ += n;
    }
    std::vector<Vec3> vecs(std::uint64_t n, const char* what) {
        std::vector<Vec3> v(static_cast<std::size_t>(n));
        for (Vec3& x : v) {
            x.x = get<double>(what);
            x.y = get<double>(what);
            x.z = get<double>(what);
        }
        return v;
    }
    std::vector<double> doubles(std::uint64_t n, const char* what) {
        std::vector<double> v(static_cast<std::size_t>(n));
        bytes(v.data(), v.size() * sizeof(double), what);
        return v;
    }
    bool atEnd() const { return pos_ == data_.size(); }

  private:
    std::vector<char> data_;
    std::size_t pos_ = 0;
};

void expectCount(std::uint64_t got, std::uint64_t expected, const char* what) {
    if (got != 0 && got != expected) {
        throw RenderError(std::string("snapshot file: ") + what + " count " + std::to_string(got) +
                          " must be 0 or " + std::to_string(expected));
    }
}

}  // namespace

void writeSnapshot(std::ostream& out, const snapshot::Snapshot& s) {
    Writer w(out);
    w.bytes(kMagic, sizeof kMagic);
    w.put(kSnapshotFormatVersion);
    w.put(static_cast<std::uint32_t>((s.symmetricAboutY0 ? kFlagSymmetric : 0u) |
                                     (s.grid ? kFlagGrid : 0u)));
    w.put(s.time);
    w.put(static_cast<std::int64_t>(s.step));
    w.put(static_cast<std::uint32_t>(s.caseName.size()));
    w.bytes(s.caseName.data(), s.caseName.size());

    const auto& sf = s.surface;
    w.put(static_cast<std::uint64_t>(sf.nodes.size()));
    w.put(static_cast<std::uint64_t>(sf.panels.size()));
    w.put(static_cast<std::uint64_t>(sf.cp.size()));
    w.put(static_cast<std::uint64_t>(sf.displacement.size()));
    w.vecs(sf.nodes);
    for (const auto& p : sf.panels) {
        for (int n : p)
            w.put(static_cast<std::int32_t>(n));
    }
    w.doubles(sf.cp);
    w.vecs(sf.displacement);

    const auto& pf = s.particles;
    w.put(static_cast<std::uint64_t>(pf.position.size()));
    w.put(static_cast<std::uint64_t>(pf.vorticityMagnitude.size()));
    w.vecs(pf.position);
    w.vecs(pf.alpha);
    w.doubles(pf.coreRadius);
    w.doubles(pf.vorticityMagnitude);

    if (s.grid) {
        const auto& g = *s.grid;
        for (int a = 0; a < 3; ++a)
            w.put(g.origin[a]);
        for (int a = 0; a < 3; ++a)
            w.put(g.spacing[a]);
        for (int a = 0; a < 3; ++a)
            w.put(static_cast<std::int32_t>(g.dims[a]));
        w.put(static_cast<std::uint64_t>(g.q.size()));
        w.put(static_cast<std::uint64_t>(g.vorticity.size()));
        w.doubles(g.q);
        w.vecs(g.vorticity);
    }
    w.bytes(kTrailer, sizeof kTrailer);
    if (!out) {
        throw RenderError("could not write the snapshot stream");
    }
}

snapshot::Snapshot readSnapshot(std::istream& in) {
    Reader r(
        std::vector<char>{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()});
    char magic[8];
    r.bytes(magic, sizeof magic, "the header");
    if (std::memcmp(magic, kMagic, sizeof magic) != 0) {
        throw RenderError("not a mantafsi snapshot file (bad magic bytes)");
    }
    const auto version = r.get<std::uint32_t>("the header");
    if (version != kSnapshotFormatVersion) {
        throw RenderError("snapshot format version " + std::to_string(version) +
                          " is not supported (this build reads " +
                          std::to_string(kSnapshotFormatVersion) + ")");
    }
    const auto flags = r.get<std::uint32_t>("the header");
    snapshot::Snapshot s;
    s.symmetricAboutY0 = (flags & kFlagSymmetric) != 0;
    s.time = r.get<double>("the header");
    s.step = r.get<std::int64_t>("the header");
    const auto nameLength = r.get<std::uint32_t>("the header");
    s.caseName.resize(nameLength);
    r.bytes(s.caseName.data(), nameLength, "the case name");

    auto& sf = s.surface;
    const auto nNodes = r.count("surface nodes", 24);
    const auto nPanels = r.count("surface panels", 16);
    const auto nCp = r.count("surface cp values", 8);
    const auto nDisp = r.count("surface displacements", 24);
    expectCount(nCp, nPanels, "surface cp");
    expectCount(nDisp, nNodes, "surface displacement");
    sf.nodes = r.vecs(nNodes, "surface nodes");
    sf.panels.resize(static_cast<std::size_t>(nPanels));
    for (std::size_t p = 0; p < sf.panels.size(); ++p) {
        for (int& n : sf.panels[p]) {
            n = r.get<std::int32_t>("surface panels");
            if (n < 0 || static_cast<std::uint64_t>(n) >= nNodes) {
                throw RenderError("snapshot file: panel " + std::to_string(p) + " refers to node " +
                                  std::to_string(n) + " of " + std::to_string(nNodes));
            }
        }
    }
    sf.cp = r.doubles(nCp, "surface cp values");
    sf.displacement = r.vecs(nDisp, "surface displacements");

    auto& pf = s.particles;
    const auto nParticles = r.count("particles", 56);
    const auto nW = r.count("particle vorticity magnitudes", 8);
    expectCount(nW, nParticles, "particle vorticity magnitude");
    pf.position = r.vecs(nParticles, "particle positions");
    pf.alpha = r.vecs(nParticles, "particle strengths");
    pf.coreRadius = r.doubles(nParticles, "particle core radii");
    pf.vorticityMagnitude = r.doubles(nW, "particle vorticity magnitudes");

    if (flags & kFlagGrid) {
        snapshot::GridField g;
        for (int a = 0; a < 3; ++a)
            g.origin[a] = r.get<double>("the grid header");
        for (int a = 0; a < 3; ++a)
            g.spacing[a] = r.get<double>("the grid header");
        for (int a = 0; a < 3; ++a) {
            g.dims[a] = r.get<std::int32_t>("the grid header");
            if (g.dims[a] < 0) {
                throw RenderError("snapshot file: grid dims must be non-negative");
            }
        }
        const auto nQ = r.count("grid Q values", 8);
        const auto nVort = r.count("grid vorticity vectors", 24);
        if (nQ != g.pointCount()) {
            throw RenderError("snapshot file: grid has " + std::to_string(g.pointCount()) +
                              " points but " + std::to_string(nQ) + " Q values");
        }
        expectCount(nVort, g.pointCount(), "grid vorticity");
        g.q = r.doubles(nQ, "grid Q values");
        g.vorticity = r.vecs(nVort, "grid vorticity vectors");
        s.grid = std::move(g);
    }
    char trailer[4];
    r.bytes(trailer, sizeof trailer, "the trailer");
    if (std::memcmp(trailer, kTrailer, sizeof trailer) != 0 || !r.atEnd()) {
        throw RenderError(
            "snapshot file: missing or misplaced trailer (file damaged or not version 1)");
    }
    return s;
}

void writeSnapshotFile(const std::filesystem::path& path, const snapshot::Snapshot& snapshot) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) {
        throw RenderError("cannot open snapshot file '" + path.string() + "' for writing");
    }
    writeSnapshot(out, snapshot);
    out.flush();
    if (!out) {
        throw RenderError("cannot write snapshot file '" + path.string() + "'");
    }
}

snapshot::Snapshot readSnapshotFile(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw RenderError("cannot open snapshot file '" + path.string() + "'");
    }
    try {
        return readSnapshot(in);
    } catch (const RenderError& e) {
        throw RenderError("'" + path.string() + "': " + e.what());
    }
}

}  // namespace mantafsi::render
