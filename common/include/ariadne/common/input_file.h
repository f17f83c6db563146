#pragma once
// Files the tools read from outside (scenes, meshes, settings, keys): each is opened once, must be
// a regular file within the limit of its kind, and is read no further than that limit, so a
// device, a FIFO or a file that grows while read cannot exhaust memory. Setup only.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace ariadne {

// The limits, in bytes (docs/scenes.md, docs/operations.md). Far above any real file of the kind.
inline constexpr std::uint64_t kMaxSceneBytes = 16ull << 20;  // scene XML
inline constexpr std::uint64_t kMaxMeshBytes = 256ull << 20;  // STL/OBJ: ~5 M binary STL triangles
inline constexpr std::uint64_t kMaxConfigBytes = 1ull << 20;  // YAML settings files
inline constexpr std::uint64_t kMaxKeyBytes = 4096;           // a key file: one line of hex

struct InputFileInfo {
  std::uint64_t size = 0;
  unsigned permissions = 0;  // st_mode & 07777
};

// Stats `path` through an open descriptor. Throws InputError(path, 0, ...) when it cannot be
// opened ("cannot open <what> file"), is not a regular file (a directory, device, FIFO or
// socket) or is larger than max_bytes ("is N bytes, the limit for <what> files is M").
InputFileInfo checkInputFile(const std::string& path, std::uint64_t max_bytes, const std::string& what);

// The checks above, then the file's bytes, read in pieces of at most `piece` bytes handed to
// `on`; refuses a file that grows past max_bytes while read. Returns what checkInputFile would.
InputFileInfo streamInputFile(const std::string& path, std::uint64_t max_bytes, const std::string& what,
                              const std::function<void(const char*, std::size_t)>& on, std::size_t piece = 64 * 1024);

// The whole file as a string, checked and bounded as above.
std::string readInputFile(const std::string& path, std::uint64_t max_bytes, const std::string& what,
                          InputFileInfo* info = nullptr);

}  // namespace ariadne
