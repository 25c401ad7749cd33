#pragma once
// The glmark2 bunny in metres and its Registrar, built once per test runner and shared by the registration
// tests that align against it.

#include "registration/icp.h"
#include "support/test_meshes.h"
#include "synthetic_case.h"

namespace scanpaint::test {

inline const Mesh& registration_bunny() {
  static const Mesh mesh = glmark2_bunny_in_metres(glmark2_bunny_path());
  return mesh;
}

inline const registration::Registrar& registration_bunny_registrar() {
  static const registration::Registrar registrar(registration_bunny());
  return registrar;
}

}  // namespace scanpaint::test
