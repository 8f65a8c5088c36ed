#pragma once
// Checkpoints: a run's complete state in one file, to continue it later to the same bits (forcelab run
// --checkpoint, forcelab resume).
//
// The file: the line "forcelab checkpoint", a format version (uint32), the payload's size (uint64), the
// payload, and its CRC-32 (zlib's). The payload: the build that wrote it (forcelab's version and the
// compiler's), the scene (its source name, its text, its overrides) and the Simulation's state
// (Simulation::save). It is written to PATH.tmp, flushed to the disk and renamed over PATH, so a crash at
// any moment leaves either the previous checkpoint or the new one, whole.
#include <string>

#include "core/registry.h"
#include "core/scene.h"
#include "engine/simulation.h"

namespace forcelab {

inline constexpr std::uint32_t kCheckpointFormat = 1;

// forcelab's version and the compiler's: two builds alike in both resume each other's checkpoints bitwise.
std::string build_fingerprint();

// Writes the scene and the simulation's state to path, atomically. Throws InputError when it cannot.
void write_checkpoint(const std::string& path, const Scene& scene, const Simulation& sim);

struct Resumed {
  Scene scene;
  Simulation sim;
};
// Reads a checkpoint: the scene read again from its text and overrides, and a simulation in the saved
// state. Throws InputError (one line) for a file that is missing, truncated, corrupted, of another format
// version, or written by another build (unless allow_different_build), or whose model or integrator is not
// registered.
Resumed read_checkpoint(const std::string& path, const Registry& registry, bool allow_different_build);

}  // namespace forcelab
