#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "mantafsi/render/VtkWriter.hpp"

namespace mantafsi::render {
namespace {

// A small XML reader for the subset VTK writes (declaration, elements, attributes, text).
// Throws std::runtime_error on anything malformed, so well-formedness is what it checks.
struct Element {
    std::string name;
    std::map<std::string, std::string> attr;
    std::string text;
    std::vector<std::unique_ptr<Element>> children;
    Element* parent = nullptr;

    std::vector<const Element*> all(const std::string& n) const {
        std::vector<const Element*> out;
        for (const auto& c : children) {
            if (c->name == n) out.push_back(c.get());
            for (const Element* d : c->all(n))
                out.push_back(d);
        }
        return out;
    }
    const Element* first(const std::string& n) const {
        const auto v = all(n);
        if (v.empty()) throw std::runtime_error("no element " + n);
        return v.front();
    }
};

std::unique_ptr<Element> parseXml(const std::string& s) {
    std::size_t i = 0;
    auto fail = [&](const std::string& why) {
        throw std::runtime_error(why + " at offset " + std::to_string(i));
    };
    auto skipSpace = [&] {
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i])))
            ++i;
    };
    auto name = [&] {
        const std::size_t b = i;
        while (i < s.size() &&
               (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_' || s[i] == ':'))
            ++i;
        if (b == i) fail("expected a name");
        return s.substr(b, i - b);
    };
    skipSpace();
    if (s.compare(i, 5, "<?xml") == 0) {
        i = s.find("?>", i);
        if (i == std::string::npos) fail("unterminated declaration");
        i += 2;
    }
    auto root = std::make_unique<Element>();
    root->name = "#document";
    Element* cur = root.get();
    while (true) {
        const std::size_t lt = s.find('<', i);
        if (lt == std::string::npos) {
            for (; i < s.size(); ++i)
                if (!std::isspace(static_cast<unsigned char>(s[i])))
                    fail("text after the root element");
            break;
        }
        cur->text += s.substr(i, lt - i);
        i = lt + 1;
        if (i < s.size() && s[i] == '/') {
            ++i;
            const std::string n = name();
            if (n != cur->name) fail("</" + n + "> closes <" + cur->name + ">");
            skipSpace();
            if (s[i++] != '>') fail("expected >");
            cur = cur->parent;
            if (cur == nullptr) fail("unbalanced close");
            continue;
        }
        auto e = std::make_unique<Element>();
        e->name = name();
        e->parent = cur;
        while (true) {
            skipSpace();
            if (i >= s.size()) fail("unterminated tag");
            if (s[i] == '/' || s[i] == '>') break;
            const std::string a = name();
            skipSpace();
            if (s[i++] != '=') fail("expected =");
            skipSpace();
            if (s[i++] != '"') fail("expected quote");
            const std::size_t end = s.find('"', i);
            if (end == std::string::npos) fail("unterminated attribute");
            if (e->attr.count(a)) fail("duplicate attribute " + a);
            e->attr[a] = s.substr(i, end - i);
            i = end + 1;
        }
        const bool selfClosing = s[i] == '/';
        i += selfClosing ? 2 : 1;
        Element* raw = e.get();
        cur->children.push_back(std::move(e));
        if (!selfClosing) cur = raw;
    }
    if (cur != root.get()) throw std::runtime_error("element <" + cur->name + "> is not closed");
    if (root->children.size() != 1) throw std::runtime_error("expected exactly one root element");
    return root;
}

std::vector<double> numbers(const Element* e) {
    std::istringstream in(e->text);
    std::vector<double> v;
    double x;
    while (in >> x)
        v.push_back(x);
    if (!in.eof()) throw std::runtime_error("non-numeric text in " + e->name);
    return v;
}

const Element* array(const Element* root, const std::string& name) {
    for (const Element* a : root->all("DataArray"))
        if (a->attr.count("Name") && a->attr.at("Name") == name) return a;
    throw std::runtime_error("no DataArray " + name);
}

std::size_t components(const Element* a) {
    return a->attr.count("NumberOfComponents") ? std::stoul(a->attr.at("NumberOfComponents")) : 1;
}

snapshot::Snapshot sample() {
    snapshot::Snapshot s;
    s.time = 0.375;
    s.caseName = "vtk";
    s.surface.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1.0 / 3.0}};
    s.surface.panels = {{0, 1, 2, 3}, {0, 1, 4, 4}, {1, 2, 4, 4}};
    s.surface.cp = {-0.25, 0.1, 1.0 / 7.0};
    s.surface.displacement = {{0, 0, 0.01}, {0, 0, 0.02}, {0, 0, 0.03}, {0, 0, 0.04}, {1e-7, 0, 0}};
    for (int i = 0; i < 7; ++i) {
        s.particles.position.push_back({0.1 * i, 0.2, -0.3});
        s.particles.alpha.push_back({1e-3 * i, 0.0, -2e-3});
        s.particles.coreRadius.push_back(0.05 + 0.001 * i);
        s.particles.vorticityMagnitude.push_back(3.0 * i);
    }
    snapshot::GridField g;
    g.origin = {-1.0, 0.5, 0.25};
    g.spacing = {0.1, 0.2, 0.3};
    g.dims = {4, 3, 2};
    for (std::size_t i = 0; i < g.pointCount(); ++i) {
        g.q.push_back(0.1 * static_cast<double>(i) - 1.0);
        g.vorticity.push_back({static_cast<double>(i), 0.5, -0.25});
    }
    s.grid = g;
    return s;
}

TEST(VtkWriter, ParticlesVtpIsWellFormedWithDeclaredSizes) {
    const auto s = sample();
    std::ostringstream out;
    writeParticlesVtp(out, s.particles, s.time);
    const auto doc = parseXml(out.str());
    const Element* piece = doc->first("Piece");
    const std::size_t n = std::stoul(piece->attr.at("NumberOfPoints"));
    ASSERT_EQ(n, s.particles.particleCount());
    EXPECT_EQ(std::stoul(piece->attr.at("NumberOfVerts")), n);
    EXPECT_EQ(numbers(doc->first("Points")->first("DataArray")).size(), 3 * n);
    for (const char* name : {"alpha", "core_radius", "vorticity_magnitude"}) {
        const Element* a = array(doc.get(), name);
        EXPECT_EQ(numbers(a).size(), components(a) * n) << name;
    }
    EXPECT_EQ(numbers(array(doc.get(), "connectivity")).size(), n);
    EXPECT_EQ(numbers(array(doc.get(), "offsets")).back(), static_cast<double>(n));
    // Values read back exactly (shortest round-trip decimal form).
    EXPECT_EQ(numbers(array(doc.get(), "core_radius")), s.particles.coreRadius);
    EXPECT_EQ(numbers(array(doc.get(), "TimeValue")), std::vector<double>{0.375});
}

TEST(VtkWriter, SurfaceVtuIsWellFormedWithDeclaredSizes) {
    const auto s = sample();
    std::ostringstream out;
    writeSurfaceVtu(out, s.surface, s.time);
    const auto doc = parseXml(out.str());
    const Element* piece = doc->first("Piece");
    const std::size_t nPoints = std::stoul(piece->attr.at("NumberOfPoints"));
    const std::size_t nCells = std::stoul(piece->attr.at("NumberOfCells"));
    EXPECT_EQ(nPoints, 5u);
    EXPECT_EQ(nCells, 3u);
    EXPECT_EQ(numbers(doc->first("Points")->first("DataArray")).size(), 3 * nPoints);
    EXPECT_EQ(numbers(array(doc.get(), "Cp")), s.surface.cp);
    EXPECT_EQ(numbers(array(doc.get(), "displacement")).size(), 3 * nPoints);
    EXPECT_EQ(numbers(array(doc.get(), "connectivity")).size(), 4u + 3u + 3u);
    EXPECT_EQ(numbers(array(doc.get(), "offsets")), (std::vector<double>{4, 7, 10}));
    EXPECT_EQ(numbers(array(doc.get(), "types")), (std::vector<double>{9, 5, 5}));
}

TEST(VtkWriter, GridVtiIsWellFormedWithDeclaredSizes) {
    const auto s = sample();
    std::ostringstream out;
    writeGridVti(out, *s.grid, s.time);
    const auto doc = parseXml(out.str());
    const Element* image = doc->first("ImageData");
    EXPECT_EQ(image->attr.at("WholeExtent"), "0 3 0 2 0 1");
    EXPECT_EQ(image->attr.at("Spacing"), "0.1 0.2 0.3");
    const Element* q = array(doc.get(), "Q");
    EXPECT_EQ(numbers(q), s.grid->q);
    const Element* w = array(doc.get(), "vorticity");
    EXPECT_EQ(numbers(w).size(), 3 * s.grid->pointCount());
}

TEST(VtkWriter, PvdIndexesEveryFileWrittenForASnapshot) {
    const auto s = sample();
    const auto dir = std::filesystem::temp_directory_path() / "mantafsi-vtk-test";
    std::filesystem::create_directories(dir);
    const auto entries = writeVtkFiles(s, dir, "snap_0001");
    ASSERT_EQ(entries.size(), 3u);
    std::ostringstream out;
    writePvd(out, entries);
    const auto doc = parseXml(out.str());
    const auto sets = doc->all("DataSet");
    ASSERT_EQ(sets.size(), 3u);
    for (std::size_t i = 0; i < sets.size(); ++i) {
        EXPECT_EQ(std::stod(sets[i]->attr.at("timestep")), 0.375);
        const auto file = dir / sets[i]->attr.at("file");
        std::ifstream in(file);
        ASSERT_TRUE(in) << file;
        std::stringstream buf;
        buf << in.rdbuf();
        EXPECT_NO_THROW(parseXml(buf.str())) << file;
    }
}

}  // namespace
}  // namespace mantafsi::render
