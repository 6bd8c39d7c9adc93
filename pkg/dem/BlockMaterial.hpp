#pragma once
// Material of a block and the joint properties it brings to its contacts
// (Hart, Cundall & Lemos 1988). As in 3DEC, joint stiffnesses are per unit
// contact area (stress per unit overlap or slip, Pa/m) and cohesion and
// tensile strength are stresses; a contact scales them by its area.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pkg/common/Parameter.hpp"

namespace rockscour::dem {

struct BlockMaterial {
  double density;             // [kg/m^3]
  double normalStiffness;     // jkn [Pa/m]
  double shearStiffness;      // jks [Pa/m]
  double frictionAngle;       // phi [rad]
  double cohesion;            // c: shear strength at zero normal stress [Pa]; lost at first slip
  double tensileStrength;     // T: tensile strength [Pa]; lost at first failure
  // Normal dashpot as a fraction of critical damping of the contact's
  // mass-spring pair, 2 zeta sqrt(m_eff kn A); 0 keeps collisions elastic.
  double normalDampingRatio;  // zeta [-]

  BlockMaterial();  // every field at its declared default (kBlockMaterialFields)
  // Refuses a value outside its declared limits, naming the parameter as
  // spelled in `spelling`, after `where` ("material 2").
  void validate(const std::string& where, Spelling spelling = Spelling::Python) const;
};

// The material's parameters, declared once: each row is a parameter of
// BlockMat, BlockSystem.add_material and their help, and the field it sets.
struct BlockMaterialField {
  Parameter parameter;
  double BlockMaterial::*field;
};
inline constexpr BlockMaterialField kBlockMaterialFields[] = {
    {Parameter::numberOf("density", "kg/m^3", 2600, "density of the rock").above(0), &BlockMaterial::density},
    {Parameter::numberOf("normal_stiffness", "Pa/m", 1e10, "joint normal stiffness jkn, per unit contact area")
         .above(0),
     &BlockMaterial::normalStiffness},
    {Parameter::numberOf("shear_stiffness", "Pa/m", 1e10, "joint shear stiffness jks, per unit contact area")
         .atLeast(0),
     &BlockMaterial::shearStiffness},
    {Parameter::numberOf("friction_angle", "rad", 0.5235987755982988, "joint friction angle phi (30 degrees)")
         .atLeast(0).below(1.5707963267948966),
     &BlockMaterial::frictionAngle},
    {Parameter::numberOf("cohesion", "Pa", 0, "cohesion c of bonded joints: shear strength at zero normal stress")
         .atLeast(0),
     &BlockMaterial::cohesion},
    {Parameter::numberOf("tensile_strength", "Pa", 0, "tensile strength T of bonded joints").atLeast(0),
     &BlockMaterial::tensileStrength},
    {Parameter::numberOf("normal_damping", "", 0,
                         "normal dashpot as a fraction of critical damping (0: elastic impacts)")
         .atLeast(0).atMost(1),
     &BlockMaterial::normalDampingRatio},
};

inline constexpr ParameterTable kBlockMaterialParameters{"block material", kBlockMaterialFields};

inline BlockMaterial::BlockMaterial() {
  for (const BlockMaterialField& f : kBlockMaterialFields) this->*f.field = f.parameter.number;
}

inline void BlockMaterial::validate(const std::string& where, Spelling spelling) const {
  for (const BlockMaterialField& f : kBlockMaterialFields)
    try {
      f.parameter.check(this->*f.field, f.parameter.spelled(spelling), spelling);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + ": " + e.what());
    }
}

// Joint properties of a contact between two materials: stiffnesses by the
// harmonic mean (equal to either when both are the same, dominated by the
// softer one), strengths by the weaker side.
struct JointProperties {
  double kn = 0, ks = 0, tanFriction = 0, cohesion = 0, tensileStrength = 0, dampingRatio = 0;

  static JointProperties between(const BlockMaterial& a, const BlockMaterial& b) {
    auto harmonic = [](double x, double y) { return x + y > 0 ? 2 * x * y / (x + y) : 0.0; };
    JointProperties j;
    j.kn = harmonic(a.normalStiffness, b.normalStiffness);
    j.ks = harmonic(a.shearStiffness, b.shearStiffness);
    j.tanFriction = std::tan(std::min(a.frictionAngle, b.frictionAngle));
    j.cohesion = std::min(a.cohesion, b.cohesion);
    j.tensileStrength = std::min(a.tensileStrength, b.tensileStrength);
    j.dampingRatio = 0.5 * (a.normalDampingRatio + b.normalDampingRatio);
    return j;
  }

  // The same joint over a contact of `area` [m^2]: stiffnesses in N/m and
  // strengths in N, as the contact law takes them.
  JointProperties overArea(double area) const {
    JointProperties j = *this;
    j.kn *= area;
    j.ks *= area;
    j.cohesion *= area;
    j.tensileStrength *= area;
    return j;
  }
};

}  // namespace rockscour::dem
