// capsim/io/files.hpp -- crash-safe file writing.
//
// Every output file capsim writes goes through write_file_atomic(): the content is written to
// "<path>.tmp.<pid>", flushed, and renamed over <path>, so a kill at any moment leaves either
// the old or the new file, never a torn one.
#pragma once

#include <string>
#include <string_view>

namespace capsim::io {

void write_file_atomic(const std::string& path, std::string_view content);
/// Creates a folder and its parents; throws IoError naming the path on failure.
void make_directories(const std::string& path);

} // namespace capsim::io
