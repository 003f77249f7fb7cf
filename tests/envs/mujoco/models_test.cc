// The MJCF models (envs/mujoco/models: gym's XMLs) against the env headers' spec comments:
// dimensions, masses computed by hand from the geoms, and the local-coordinate Hopper/Walker2d
// against the original global-frame description compiled by MuJoCo itself.
#include <mujoco/mujoco.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "core/error.h"
#include "core/serialize.h"
#include "envs/mujoco/halfcheetah.h"
#include "envs/mujoco/hopper.h"
#include "envs/mujoco/humanoid.h"
#include "envs/mujoco/walker2d.h"

namespace qwr::envs {
namespace {

// exact capsule mass at density 1000: cylinder of length 2 * half_length plus a sphere
double CapsuleMass(double radius, double length) {
  return 1000.0 * std::numbers::pi * (radius * radius * length + 4.0 / 3.0 * std::pow(radius, 3));
}
double SphereMass(double radius) {
  return 1000.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(radius, 3);
}

double TotalMass(const mjModel* m) {
  double total = 0.0;
  for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
  return total;
}

TEST_CASE("HalfCheetah has 9 dofs, 6 actuators, 8 bodies and weighs 14 kg") {
  HalfCheetah env;
  const mjModel* m = env.model();
  CHECK(m->nq == 9);
  CHECK(m->nv == 9);
  CHECK(m->nu == 6);
  CHECK(m->nbody == 8);
  CHECK(TotalMass(m) == Approx(14.0).epsilon(1e-9));
  CHECK(m->opt.timestep == 0.01);
  CHECK(m->opt.integrator == mjINT_EULER);
  CHECK(env.frame_skip() == 5);
}

TEST_CASE("Hopper body masses are the exact capsule masses, 15.82 kg in total") {
  Hopper env;
  const mjModel* m = env.model();
  CHECK(m->nq == 6);
  CHECK(m->nv == 6);
  CHECK(m->nu == 3);
  CHECK(m->nbody == 5);
  // torso 1.45 -> 1.05 (r .05), thigh 1.05 -> .6 (r .05), leg .6 -> .1 (r .04), foot .39 (r .06)
  const double expected[] = {0.0, CapsuleMass(0.05, 0.4), CapsuleMass(0.05, 0.45),
                             CapsuleMass(0.04, 0.5), CapsuleMass(0.06, 0.39)};
  for (int b = 0; b < 5; ++b) CHECK(m->body_mass[b] == Approx(expected[b]).epsilon(1e-9));
  CHECK(TotalMass(m) == Approx(15.82).epsilon(0.01));
  CHECK(m->opt.timestep == 0.002);
  CHECK(m->opt.integrator == mjINT_RK4);
  CHECK(env.frame_skip() == 4);
}

TEST_CASE("Walker2d body masses are the exact capsule masses, 23.68 kg in total") {
  Walker2d env;
  const mjModel* m = env.model();
  CHECK(m->nq == 9);
  CHECK(m->nv == 9);
  CHECK(m->nu == 6);
  CHECK(m->nbody == 8);
  const double thigh = CapsuleMass(0.05, 0.45), leg = CapsuleMass(0.04, 0.5),
               foot = CapsuleMass(0.06, 0.2);
  const double expected[] = {0.0, CapsuleMass(0.05, 0.4), thigh, leg, foot, thigh, leg, foot};
  for (int b = 0; b < 8; ++b) CHECK(m->body_mass[b] == Approx(expected[b]).epsilon(1e-9));
  CHECK(TotalMass(m) == Approx(23.68).epsilon(0.01));
  CHECK(env.frame_skip() == 4);
}

TEST_CASE("Humanoid has 24 qpos, 23 dofs, 17 actuators, 14 bodies and weighs 42.1 kg") {
  Humanoid env;
  const mjModel* m = env.model();
  CHECK(m->nq == 24);
  CHECK(m->nv == 23);
  CHECK(m->nu == 17);
  CHECK(m->nbody == 14);
  CHECK(TotalMass(m) == Approx(42.1).epsilon(0.01));
  // torso: capsule .14 (r .07) + head sphere (r .09) + uwaist capsule .12 (r .06)
  CHECK(m->body_mass[1] ==
        Approx(CapsuleMass(0.07, 0.14) + SphereMass(0.09) + CapsuleMass(0.06, 0.12)).epsilon(1e-9));
  CHECK(m->body_mass[1] == Approx(8.91).epsilon(0.01));
  // lower arm + hand: capsule from .01 to .17 along (1, 1, 1) (r .031) + sphere (r .04)
  const double larm = CapsuleMass(0.031, 0.16 * std::sqrt(3.0)) + SphereMass(0.04);
  const int right_lower_arm = mj_name2id(m, mjOBJ_BODY, "right_lower_arm");
  CHECK(m->body_mass[right_lower_arm] == Approx(larm).epsilon(1e-9));
  CHECK(m->body_mass[right_lower_arm] == Approx(1.23).epsilon(0.01));
  CHECK(m->opt.timestep == 0.003);
  CHECK(m->opt.solver == mjSOL_PGS);
  CHECK(m->opt.iterations == 50);
  CHECK(env.frame_skip() == 5);
  // the action range is the motor default, which no actuator overrides
  for (int i = 0; i < m->nu; ++i) {
    CHECK(m->actuator_ctrlrange[2 * i] == -0.4);
    CHECK(m->actuator_ctrlrange[2 * i + 1] == 0.4);
  }
}

// gym's original hopper.xml and walker2d.xml, in the global frame, for MuJoCo 2.2 to convert
constexpr const char* kHopperGlobal = R"(
<mujoco model="hopper">
  <compiler angle="degree" coordinate="global" inertiafromgeom="true"/>
  <option integrator="RK4" timestep="0.002"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom conaffinity="1" condim="1" contype="1" margin="0.001" solimp=".8 .8 .01" solref=".02 1"/>
    <motor ctrllimited="true" ctrlrange="-.4 .4"/>
  </default>
  <worldbody>
    <geom conaffinity="1" condim="3" name="floor" pos="0 0 0" size="20 20 .125" type="plane"/>
    <body name="torso" pos="0 0 1.25">
      <joint armature="0" axis="1 0 0" damping="0" limited="false" name="rootx" pos="0 0 0" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 0 1" damping="0" limited="false" name="rootz" pos="0 0 0" ref="1.25" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 1 0" damping="0" limited="false" name="rooty" pos="0 0 1.25" stiffness="0" type="hinge"/>
      <geom friction="0.9" fromto="0 0 1.45 0 0 1.05" name="torso_geom" size="0.05" type="capsule"/>
      <body name="thigh" pos="0 0 1.05">
        <joint axis="0 -1 0" name="thigh_joint" pos="0 0 1.05" range="-150 0" type="hinge"/>
        <geom friction="0.9" fromto="0 0 1.05 0 0 0.6" name="thigh_geom" size="0.05" type="capsule"/>
        <body name="leg" pos="0 0 0.35">
          <joint axis="0 -1 0" name="leg_joint" pos="0 0 0.6" range="-150 0" type="hinge"/>
          <geom friction="0.9" fromto="0 0 0.6 0 0 0.1" name="leg_geom" size="0.04" type="capsule"/>
          <body name="foot" pos="0.13 0 0">
            <joint axis="0 -1 0" name="foot_joint" pos="0 0 0.1" range="-45 45" type="hinge"/>
            <geom friction="2.0" fromto="-0.13 0 0.1 0.26 0 0.1" name="foot_geom" size="0.06" type="capsule"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="200.0" joint="thigh_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="200.0" joint="leg_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="200.0" joint="foot_joint"/>
  </actuator>
</mujoco>
)";

constexpr const char* kWalkerGlobal = R"(
<mujoco model="walker2d">
  <compiler angle="degree" coordinate="global" inertiafromgeom="true"/>
  <option integrator="RK4" timestep="0.002"/>
  <default>
    <joint armature="0.01" damping=".1" limited="true"/>
    <geom conaffinity="0" condim="3" contype="1" density="1000" friction=".7 .1 .1"/>
  </default>
  <worldbody>
    <geom conaffinity="1" condim="3" name="floor" pos="0 0 0" size="40 40 40" type="plane"/>
    <body name="torso" pos="0 0 1.25">
      <joint armature="0" axis="1 0 0" damping="0" limited="false" name="rootx" pos="0 0 0" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 0 1" damping="0" limited="false" name="rootz" pos="0 0 0" ref="1.25" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 1 0" damping="0" limited="false" name="rooty" pos="0 0 1.25" stiffness="0" type="hinge"/>
      <geom friction="0.9" fromto="0 0 1.45 0 0 1.05" name="torso_geom" size="0.05" type="capsule"/>
      <body name="thigh" pos="0 0 1.05">
        <joint axis="0 -1 0" name="thigh_joint" pos="0 0 1.05" range="-150 0" type="hinge"/>
        <geom friction="0.9" fromto="0 0 1.05 0 0 0.6" name="thigh_geom" size="0.05" type="capsule"/>
        <body name="leg" pos="0 0 0.35">
          <joint axis="0 -1 0" name="leg_joint" pos="0 0 0.6" range="-150 0" type="hinge"/>
          <geom friction="0.9" fromto="0 0 0.6 0 0 0.1" name="leg_geom" size="0.04" type="capsule"/>
          <body name="foot" pos="0.2 0 0">
            <joint axis="0 -1 0" name="foot_joint" pos="0 0 0.1" range="-45 45" type="hinge"/>
            <geom friction="0.9" fromto="0 0 0.1 0.2 0 0.1" name="foot_geom" size="0.06" type="capsule"/>
          </body>
        </body>
      </body>
      <body name="thigh_left" pos="0 0 1.05">
        <joint axis="0 -1 0" name="thigh_left_joint" pos="0 0 1.05" range="-150 0" type="hinge"/>
        <geom friction="0.9" fromto="0 0 1.05 0 0 0.6" name="thigh_left_geom" size="0.05" type="capsule"/>
        <body name="leg_left" pos="0 0 0.35">
          <joint axis="0 -1 0" name="leg_left_joint" pos="0 0 0.6" range="-150 0" type="hinge"/>
          <geom friction="0.9" fromto="0 0 0.6 0 0 0.1" name="leg_left_geom" size="0.04" type="capsule"/>
          <body name="foot_left" pos="0.2 0 0">
            <joint axis="0 -1 0" name="foot_left_joint" pos="0 0 0.1" range="-45 45" type="hinge"/>
            <geom friction="1.9" fromto="0 0 0.1 0.2 0 0.1" name="foot_left_geom" size="0.06" type="capsule"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="thigh_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="leg_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="foot_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="thigh_left_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="leg_left_joint"/>
    <motor ctrllimited="true" ctrlrange="-1.0 1.0" gear="100" joint="foot_left_joint"/>
  </actuator>
</mujoco>
)";

// compiles an MJCF string through a temporary file
mjModel* CompileString(const std::string& xml, const std::string& name) {
  const std::filesystem::path path =
      std::filesystem::path(QWR_BINARY_DIR) / ("mujoco_test_" + name + ".xml");
  std::ofstream(path) << xml;
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.string().c_str(), nullptr, error, sizeof(error));
  std::filesystem::remove(path);
  INFO(error);
  REQUIRE(m != nullptr);
  return m;
}

void CheckClose(const mjtNum* a, const mjtNum* b, int n, const char* what) {
  for (int i = 0; i < n; ++i) {
    INFO(what << "[" << i << "]");
    CHECK(a[i] == Approx(b[i]).margin(1e-9).epsilon(0));
  }
}

template <typename T>
void CheckSame(const T* a, const T* b, int n, const char* what) {
  for (int i = 0; i < n; ++i) {
    INFO(what << "[" << i << "]");
    CHECK(a[i] == b[i]);
  }
}

// rotation matrices of n quaternions (q and -q are the same rotation)
std::vector<mjtNum> Rotations(const mjtNum* quats, int n) {
  std::vector<mjtNum> out(9 * n);
  for (int i = 0; i < n; ++i) mju_quat2Mat(out.data() + 9 * i, quats + 4 * i);
  return out;
}

// body inertia tensors in the body frame: R(iquat) diag(inertia) R^T; the principal axes of a
// symmetric body are not unique, the tensor is
std::vector<mjtNum> InertiaTensors(const mjModel* m) {
  std::vector<mjtNum> out(9 * m->nbody);
  for (int b = 0; b < m->nbody; ++b) {
    mjtNum r[9];
    mju_quat2Mat(r, m->body_iquat + 4 * b);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        mjtNum sum = 0;
        for (int k = 0; k < 3; ++k) sum += r[3 * i + k] * m->body_inertia[3 * b + k] * r[3 * j + k];
        out[9 * b + 3 * i + j] = sum;
      }
    }
  }
  return out;
}

void CompareModels(const mjModel* local, const mjModel* global) {
  REQUIRE(local->nbody == global->nbody);
  REQUIRE(local->njnt == global->njnt);
  REQUIRE(local->ngeom == global->ngeom);
  REQUIRE(local->nq == global->nq);
  REQUIRE(local->nv == global->nv);
  REQUIRE(local->nu == global->nu);
  CheckSame(local->body_parentid, global->body_parentid, local->nbody, "body_parentid");
  CheckClose(local->body_pos, global->body_pos, 3 * local->nbody, "body_pos");
  CheckClose(Rotations(local->body_quat, local->nbody).data(),
             Rotations(global->body_quat, global->nbody).data(), 9 * local->nbody, "body_quat");
  CheckClose(local->body_ipos, global->body_ipos, 3 * local->nbody, "body_ipos");
  CheckClose(InertiaTensors(local).data(), InertiaTensors(global).data(), 9 * local->nbody,
             "body inertia tensor");
  CheckClose(local->body_mass, global->body_mass, local->nbody, "body_mass");
  CheckSame(local->geom_type, global->geom_type, local->ngeom, "geom_type");
  CheckSame(local->geom_bodyid, global->geom_bodyid, local->ngeom, "geom_bodyid");
  CheckSame(local->geom_contype, global->geom_contype, local->ngeom, "geom_contype");
  CheckSame(local->geom_conaffinity, global->geom_conaffinity, local->ngeom, "geom_conaffinity");
  CheckSame(local->geom_condim, global->geom_condim, local->ngeom, "geom_condim");
  CheckClose(local->geom_size, global->geom_size, 3 * local->ngeom, "geom_size");
  CheckClose(local->geom_pos, global->geom_pos, 3 * local->ngeom, "geom_pos");
  CheckClose(Rotations(local->geom_quat, local->ngeom).data(),
             Rotations(global->geom_quat, global->ngeom).data(), 9 * local->ngeom, "geom_quat");
  CheckClose(local->geom_friction, global->geom_friction, 3 * local->ngeom, "geom_friction");
  CheckClose(local->geom_margin, global->geom_margin, local->ngeom, "geom_margin");
  CheckClose(local->geom_solref, global->geom_solref, mjNREF * local->ngeom, "geom_solref");
  CheckClose(local->geom_solimp, global->geom_solimp, mjNIMP * local->ngeom, "geom_solimp");
  CheckSame(local->jnt_type, global->jnt_type, local->njnt, "jnt_type");
  CheckSame(local->jnt_bodyid, global->jnt_bodyid, local->njnt, "jnt_bodyid");
  CheckSame(local->jnt_limited, global->jnt_limited, local->njnt, "jnt_limited");
  CheckClose(local->jnt_pos, global->jnt_pos, 3 * local->njnt, "jnt_pos");
  CheckClose(local->jnt_axis, global->jnt_axis, 3 * local->njnt, "jnt_axis");
  CheckClose(local->jnt_range, global->jnt_range, 2 * local->njnt, "jnt_range");
  CheckClose(local->qpos0, global->qpos0, local->nq, "qpos0");
  CheckClose(local->dof_armature, global->dof_armature, local->nv, "dof_armature");
  CheckClose(local->dof_damping, global->dof_damping, local->nv, "dof_damping");
  CheckClose(local->jnt_stiffness, global->jnt_stiffness, local->njnt, "jnt_stiffness");
  CheckSame(local->actuator_trnid, global->actuator_trnid, 2 * local->nu, "actuator_trnid");
  CheckClose(local->actuator_gear, global->actuator_gear, 6 * local->nu, "actuator_gear");
  CheckClose(local->actuator_ctrlrange, global->actuator_ctrlrange, 2 * local->nu,
             "actuator_ctrlrange");
  CHECK(local->opt.timestep == global->opt.timestep);
  CHECK(local->opt.integrator == global->opt.integrator);
}

TEST_CASE("Hopper's local-coordinate model compiles to the same mjModel as the global original") {
  Hopper env;
  mjModel* global = CompileString(kHopperGlobal, "hopper_global");
  CompareModels(env.model(), global);
  mj_deleteModel(global);
}

TEST_CASE("Walker2d's local-coordinate model compiles to the same mjModel as the global original") {
  Walker2d env;
  mjModel* global = CompileString(kWalkerGlobal, "walker2d_global");
  CompareModels(env.model(), global);
  mj_deleteModel(global);
}

// sets an environment variable for one scope
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() { had_ ? (void)setenv(name_, old_.c_str(), 1) : (void)unsetenv(name_); }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

TEST_CASE("Models are found in the build's share/qwr, or in QWR_DATA_DIR alone when it is set") {
  namespace fs = std::filesystem;
  const fs::path build = QWR_BINARY_DIR;
  const std::string source_models = std::string(QWR_SOURCE_DIR) + "/envs/mujoco/models";
  // the build staged every model beside build/bin/qwr, as an install does
  {
    ScopedEnv none("QWR_DATA_DIR", "");
    CHECK(fs::equivalent(FindModelFile("hopper.xml"), build / "share/qwr/models/hopper.xml"));
    CHECK(core::ReadFile(FindModelFile("walker2d.xml")) ==
          core::ReadFile(source_models + "/walker2d.xml"));
  }
  const fs::path dir = build / "mujoco_models_test";
  fs::create_directories(dir / "models");
  fs::copy_file(source_models + "/walker2d.xml", dir / "models/walker2d.xml",
                fs::copy_options::overwrite_existing);
  {
    ScopedEnv env("QWR_DATA_DIR", dir.string());
    CHECK(fs::equivalent(FindModelFile("walker2d.xml"), dir / "models/walker2d.xml"));
    Walker2d walker;
    CHECK(walker.model()->nq == 9);
    // the variable is the one place: no fallback to the build's folder
    CHECK_THROWS_AS(FindModelFile("hopper.xml"), core::RuntimeError);
  }
  fs::remove_all(dir);
}

TEST_CASE("A missing model fails with a RuntimeError naming every path tried") {
  {
    ScopedEnv env("QWR_DATA_DIR", "/nonexistent-qwr-data");
    try {
      FindModelFile("no_such_model.xml");
      FAIL("no error");
    } catch (const core::RuntimeError& e) {
      const std::string what = e.what();
      CHECK(what.find("/nonexistent-qwr-data/models/no_such_model.xml") != std::string::npos);
      CHECK(what.find("QWR_DATA_DIR") != std::string::npos);
    }
  }
  ScopedEnv none("QWR_DATA_DIR", "");
  try {
    FindModelFile("no_such_model.xml");
    FAIL("no error");
  } catch (const core::RuntimeError& e) {
    const std::string what = e.what();
    CHECK(what.find(std::string(QWR_BINARY_DIR) + "/share/qwr/models/no_such_model.xml") !=
          std::string::npos);
    CHECK(what.find("cmake --install") != std::string::npos);
  }
}

}  // namespace
}  // namespace qwr::envs
