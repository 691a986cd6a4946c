#pragma once
// Safe output: files appear whole or not at all.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace autorig {

/// Calls writer(tmp) with a temporary path in the same folder as `path`, then
/// renames tmp to path. A `path` that exists and is not a regular file (symbolic links
/// followed: a device, a FIFO, a link to /proc/self/fd/N or to nothing) is OutputError:
/// the rename would replace the node itself. When writer throws or the rename fails, tmp is removed and
/// OutputError (or the writer's exception) propagates; `path` is left as it was.
void write_atomically(const std::string& path, const std::function<void(const std::string& tmp_path)>& writer);

/// Writes bytes to path through write_atomically.
void write_file_atomically(const std::string& path, const std::string& bytes);

/// Throws OutputError unless a file can be created beside `path` (probed with a temporary
/// file that is removed again), so long work is not done for an output that cannot be written.
void check_output_writable(const std::string& path);

/// Throws OutputError when output names the same file as input (same path after
/// normalization, or the same existing inode).
void check_output_not_input(const std::string& input, const std::string& output);

/// Whole file as bytes; InputError naming the file when it cannot be read or is not a
/// regular file (check_regular_file). max_bytes guards memory (0 = no limit): it bounds the
/// bytes read, not the size the file system reports.
std::string read_file(const std::string& path, std::size_t max_bytes = 0);

/// Throws InputError naming `path` unless it names a regular file (symbolic links
/// followed): a device such as /dev/zero reads forever and a FIFO blocks in open(), so
/// neither is opened. A missing path is "no such file", a folder "is a folder".
void check_regular_file(const std::string& path);

/// 64-bit FNV-1a of bytes: a cheap, stable fingerprint (not a cryptographic hash).
std::uint64_t fnv1a64(const std::string& bytes);

/// Throws InputError naming `source` when the JSON text nests arrays/objects deeper
/// than max_depth. tinygltf converts "extras" and "extensions" recursively, so this
/// must run before handing untrusted JSON to it (a 10^5-deep file overflows the stack).
/// Strings are skipped; the text need not be valid JSON.
void check_json_nesting(const std::string& source, const char* text, std::size_t size, int max_depth = 256);

/// "SOURCE: not valid JSON at line L, column C: PROBLEM" from a JSON parser's message. The
/// parser's own tag ("[json.exception.parse_error.101] parse error") is dropped: a user
/// needs the file and the line, in the one-line form every error has.
std::string json_error_message(const std::string& source, const std::string& parser_message);

} // namespace autorig
