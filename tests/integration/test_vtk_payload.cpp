// The VTK writers' payloads, decoded independently of test_read_back: a fluid whose cells each
// hold a different density and velocity (every component different), and a body whose nodes
// each have different positions, velocities and forces, with periodic images. Each value read
// from the file must be the value of its own cell, node and component.
#include "point_body.hpp"

#include <capsim/capsim.hpp>
#include <capsim/fluid/lbm_d3q19.hpp>
#include <capsim/io/vtk.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

using namespace capsim;

namespace {

/// The payload of the appended DataArray whose tag contains `name_attr` (e.g. Name="velocity");
/// appended raw data, UInt64 byte count before each block.
template <class T>
std::vector<T> payload(const std::string& xml, const std::string& name_attr) {
  // `name_attr` is an attribute of the DataArray, or an element (<Points>) that holds it.
  const auto at = xml.find(name_attr);
  REQUIRE(at != std::string::npos);
  const auto el = name_attr[0] == '<' ? xml.find("<DataArray", at) : xml.rfind('<', at);
  const auto tag_end = xml.find('>', el);
  const auto off_at = xml.find("offset=\"", el);
  REQUIRE(off_at < tag_end);
  const std::size_t offset = std::stoull(xml.substr(off_at + 8));
  const auto data = xml.find("<AppendedData encoding=\"raw\">");
  REQUIRE(data != std::string::npos);
  const std::size_t base = xml.find('_', data) + 1 + offset;
  std::uint64_t bytes = 0;
  REQUIRE(base + sizeof bytes <= xml.size());
  std::memcpy(&bytes, xml.data() + base, sizeof bytes);
  REQUIRE(bytes % sizeof(T) == 0);
  REQUIRE(base + sizeof bytes + bytes <= xml.size());
  std::vector<T> v(bytes / sizeof(T));
  std::memcpy(v.data(), xml.data() + base + sizeof bytes, bytes);
  return v;
}

} // namespace

TEST_CASE(".vti: density and each velocity component of each cell are the fluid's", "[io][vtk]") {
  LbmD3Q19 f(LbmD3Q19Params{.nx = 5, .ny = 4, .nz = 3});
  const GridExtent e = f.extent();
  std::vector<std::int64_t> cells;
  std::vector<double> rho, ux, uy, uz;
  for (int z = 0; z < e.nz; ++z)
    for (int y = 0; y < e.ny; ++y)
      for (int x = 0; x < e.nx; ++x) {
        cells.push_back(e.index(x, y, z));
        rho.push_back(1.0 + 0.01 * x + 0.002 * y + 0.0003 * z);
        ux.push_back(1e-3 * (1 + x));
        uy.push_back(-2e-3 * (1 + y) - 1e-4 * x);
        uz.push_back(3e-3 * (1 + z) + 1e-4 * y);
      }
  f.reinitialise(cells, rho, ux, uy, uz);
  const FluidFields fl = f.fields();
  const std::string xml = io::vti_fluid(f);
  const auto d = payload<float>(xml, "Name=\"density\"");
  const auto u = payload<float>(xml, "Name=\"velocity\"");
  REQUIRE(d.size() == e.cells());
  REQUIRE(u.size() == 3 * e.cells());
  for (std::size_t c = 0; c < e.cells(); ++c) {
    INFO("cell " << c);
    CHECK(d[c] == static_cast<float>(fl.rho[c]));
    CHECK(u[3 * c] == static_cast<float>(fl.ux[c]));
    CHECK(u[3 * c + 1] == static_cast<float>(fl.uy[c]));
    CHECK(u[3 * c + 2] == static_cast<float>(fl.uz[c]));
    // ... and the fields are the state that was set (the writer does not reinterpret them).
    CHECK(d[c] == Approx(rho[c]).epsilon(1e-6));
    CHECK(u[3 * c + 1] == Approx(uy[c]).epsilon(1e-5));
  }
}

TEST_CASE(".vtp: points, velocities and forces of each node and of its periodic images",
          "[io][vtk]") {
  // Three nodes straddling the corner of a 10 x 8 periodic box: the body plus an image along
  // x, one along y and one across the corner.
  adhesion::PointBody b("nodes", 3); // free nodes with given state, no internal force
  NodeSet& n = b.nodes();
  const double x[] = {9.2, 9.6, 10.1}, y[] = {7.3, 7.7, 8.2}, z[] = {1.5, 2.5, 3.5};
  for (std::size_t i = 0; i < 3; ++i) {
    n.x[i] = x[i], n.y[i] = y[i], n.z[i] = z[i];
    n.vx[i] = 0.1 + double(i), n.vy[i] = -0.2 - double(i), n.vz[i] = 0.3 + 2.0 * double(i);
    n.fx[i] = 1.5 + double(i), n.fy[i] = -2.5 - double(i), n.fz[i] = 3.5 + 3.0 * double(i);
  }
  const std::string xml = io::vtp_body(b, io::PeriodicBox{10.0, 8.0});
  const auto pts = payload<double>(xml, "<Points>");
  const auto vel = payload<double>(xml, "Name=\"velocity\"");
  const auto frc = payload<double>(xml, "Name=\"external_force\"");
  const auto img = payload<std::uint8_t>(xml, "Name=\"image\"");
  REQUIRE(img.size() % 3 == 0);
  const std::size_t copies = img.size() / 3;
  REQUIRE(copies == 4);
  REQUIRE(pts.size() == 3 * img.size());
  // Each copy is the body shifted by whole periods in x and y, never in z; the shifts of the
  // copies are four distinct pairs of multiples of (10, 8).
  std::vector<std::pair<double, double>> shifts;
  for (std::size_t c = 0; c < copies; ++c) {
    const double sx = pts[3 * (3 * c)] - x[0], sy = pts[3 * (3 * c) + 1] - y[0];
    CHECK(std::remainder(sx, 10.0) == Approx(0.0).margin(1e-12));
    CHECK(std::remainder(sy, 8.0) == Approx(0.0).margin(1e-12));
    for (const auto& s : shifts)
      CHECK((std::abs(s.first - sx) > 1.0 || std::abs(s.second - sy) > 1.0));
    shifts.emplace_back(sx, sy);
    CHECK(int(img[3 * c]) == (c > 0 ? 1 : 0));
    for (std::size_t i = 0; i < 3; ++i) {
      const std::size_t p = 3 * c + i;
      INFO("copy " << c << " node " << i);
      CHECK(pts[3 * p] == Approx(x[i] + sx).margin(1e-12));
      CHECK(pts[3 * p + 1] == Approx(y[i] + sy).margin(1e-12));
      CHECK(pts[3 * p + 2] == z[i]);
      CHECK(vel[3 * p] == n.vx[i]);
      CHECK(vel[3 * p + 1] == n.vy[i]);
      CHECK(vel[3 * p + 2] == n.vz[i]);
      CHECK(frc[3 * p] == n.fx[i]);
      CHECK(frc[3 * p + 1] == n.fy[i]);
      CHECK(frc[3 * p + 2] == n.fz[i]);
    }
  }
}

TEST_CASE(".pvd: one DataSet per file, parts numbered from 0 in order of appearance", "[io][vtk]") {
  io::PvdIndex idx;
  idx.add(0, "fluid", "snapshots/fluid_0.vti");
  idx.add(0, "capsule", "snapshots/capsule_0.vtp");
  idx.add(20, "fluid", "snapshots/fluid_20.vti");
  idx.add(20, "capsule", "snapshots/capsule_20.vtp");
  const std::string s = idx.str();
  CHECK(s.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" name=\"fluid\" "
               "file=\"snapshots/fluid_0.vti\"/>") != std::string::npos);
  CHECK(s.find("<DataSet timestep=\"0\" group=\"\" part=\"1\" name=\"capsule\" "
               "file=\"snapshots/capsule_0.vtp\"/>") != std::string::npos);
  CHECK(s.find("<DataSet timestep=\"20\" group=\"\" part=\"0\" name=\"fluid\" "
               "file=\"snapshots/fluid_20.vti\"/>") != std::string::npos);
  CHECK(s.find("<DataSet timestep=\"20\" group=\"\" part=\"1\" name=\"capsule\" "
               "file=\"snapshots/capsule_20.vtp\"/>") != std::string::npos);
}
