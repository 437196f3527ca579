// capsim/io/vtk.hpp -- VTK XML writers that ParaView opens: fluid fields as ImageData (.vti),
// body nodes and surfaces as PolyData (.vtp), and a .pvd collection indexing them over time.
// Binary data is written "appended raw" (no base64 overhead), little-endian, UInt64 headers.
#pragma once

#include <capsim/interfaces/elastic_body.hpp>
#include <capsim/interfaces/fluid.hpp>

#include <string>
#include <vector>

namespace capsim::io {

/// Fluid density, velocity and cell flags on the lattice (cell centres at integer coordinates).
std::string vti_fluid(const Fluid& fluid);
/// A body's nodes with velocity and external (hydrodynamic + adhesion) force, and its surfaces.
std::string vtp_body(const ElasticBody& body);

class PvdIndex {
public:
  struct Entry {
    double time;
    std::string part, file;
  };
  void add(double time, const std::string& part, const std::string& file);
  std::string str() const;
  const std::vector<Entry>& entries() const { return entries_; }
  void clear() { entries_.clear(); }

private:
  std::vector<Entry> entries_;
};

} // namespace capsim::io
