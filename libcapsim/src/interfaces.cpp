// Defaults of the interfaces' checkpoint methods: a module that does not implement them
// refuses to checkpoint with a clear message instead of silently losing its state.
#include <capsim/interfaces/adhesion.hpp>
#include <capsim/interfaces/coupling.hpp>
#include <capsim/interfaces/fluid.hpp>

#include <string>

namespace capsim {

namespace {
[[noreturn]] void unsupported(std::string_view kind, std::string_view model) {
  throw CheckpointError(std::string(kind) + " model '" + std::string(model) +
                        "' does not implement save_state/load_state, so this run cannot be "
                        "checkpointed or restarted (turn output.checkpoint_interval off)");
}
} // namespace

void Fluid::save_state(StateWriter&) const {
  unsupported("fluid", model());
}
void Fluid::load_state(StateReader&) {
  unsupported("fluid", model());
}
void Coupling::save_state(StateWriter&) const {
  unsupported("coupling", model());
}
void Coupling::load_state(StateReader&) {
  unsupported("coupling", model());
}
void Adhesion::save_state(StateWriter&) const {
  unsupported("adhesion", model());
}
void Adhesion::load_state(StateReader&) {
  unsupported("adhesion", model());
}

} // namespace capsim
