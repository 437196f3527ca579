// capsim/interfaces/coupling.hpp -- the abstract fluid-structure coupling.
//
// The coupling connects the Fluid with the surfaces of the ElasticBodies. It never steps
// either of them; per step the scheduler calls:
//   hydrodynamic_forces(step, links) -- spread the momentum the fluid exchanged on each link in
//                                       the last boundary phase onto body nodes (force = dp/dt);
//   update_geometry(step, links)     -- after the bodies moved: re-find the links crossing each
//                                       surface (cell, direction, wall velocity), mark cells
//                                       inside solid material, re-initialise uncovered cells.
// The links list is owned by the scheduler and handed to the fluid in its boundary phase.
#pragma once

#include <capsim/interfaces/common.hpp>
#include <capsim/interfaces/elastic_body.hpp>
#include <capsim/interfaces/fluid.hpp>
#include <capsim/io/state.hpp>

#include <cstddef>
#include <span>
#include <string_view>

namespace capsim {

class Coupling {
public:
  virtual ~Coupling() = default;
  virtual std::string_view model() const = 0;

  /// Called once when the scene is built; the coupling keeps the references.
  virtual void bind(Fluid& fluid, std::span<ElasticBody* const> bodies) = 0;
  virtual void hydrodynamic_forces(const StepInfo& step, const BoundaryLinks& links) = 0;
  virtual void update_geometry(const StepInfo& step, BoundaryLinks& links) = 0;

  virtual void report(GroupReport& report, const Units& units) const = 0;
  virtual void observe(Observables& out) const = 0;
  virtual std::size_t memory_bytes() const = 0;
  // --- checkpoint ------------------------------------------------------------------------
  /// Writes the module's whole state -- everything a later step or output depends on -- into
  /// `out`. Called between steps; restore with load_state on a module built from the same
  /// scene. Caches that are recomputed bit for bit from the saved state may be left out.
  virtual void save_state(StateWriter& out) const;
  /// Restores what save_state wrote; throws CheckpointError (StateReader::fail) if it does not
  /// fit this module (other sizes, other records). After a failed load the module must not
  /// be stepped (the driver stops). The default of both throws CheckpointError naming the
  /// model: a module that cannot checkpoint says so instead of losing state silently.
  virtual void load_state(StateReader& in);
};

} // namespace capsim
