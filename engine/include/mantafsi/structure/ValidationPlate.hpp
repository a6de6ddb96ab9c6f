#pragma once
// Builder of the flexible heaving plate of SPEC 8.2 (after Heathcote et al. 2008).

#include <functional>
#include <vector>

#include "mantafsi/structure/StructuralSystem.hpp"

namespace mantafsi::structure {

/// Plain parameters of the validation plate; defaults are SPEC 8.2.
struct ValidationPlateParams {
    double chord = 0.1;              ///< Along x, m.
    double span = 0.3;               ///< Along y from the root (y = 0, the wall), m.
    double E = 70e9;                 ///< Pa.
    double nu = 0.3;                 ///< Poisson's ratio.
    double rho = 1e5;                ///< Effective density, kg/m^3.
    double thickness = 0.0;          ///< m; 0 = calibrate to targetFrequency.
    double targetFrequency = 1.517;  ///< First bending frequency used when thickness = 0, Hz.
    int chordElements = 2;           ///< Shell elements along the chord.
    int spanElements = 8;            ///< Shell elements along the span.
    /// Root heave s(t) (m, +z), s(0) = 0 required; e.g. a_root (1 - cos wt) or a smoothed a_root cos.
    std::function<double(double)> heave = [](double) { return 0.0; };
};

/// The built plate.
struct ValidationPlate {
    StructuralSystem system;
    /// grid[j][i]: node at span station j (0 = root) and chord station i (0 = leading edge).
    std::vector<std::vector<NodeId>> grid;
    double thickness = 0.0;          ///< The thickness used, m.
    double firstFrequency = 0.0;     ///< First natural frequency of the built plate, Hz.
};

/// Builds a flat plate of 4-node ANCF shells in the x-y plane (normal +z), the root edge (y = 0)
/// clamped and driven in z by heave(t). With thickness = 0 the thickness is calibrated so the
/// first bending frequency equals targetFrequency (f is proportional to h for a thin plate; one
/// modal solve at a trial thickness, then rescaling, verified by a second solve).
/// Sets interfaceNodes() to every plate node. Throws std::invalid_argument naming the field.
ValidationPlate buildValidationPlate(const ValidationPlateParams& params);

}  // namespace mantafsi::structure
