#pragma once
// Reading a whole instrument file, and telling text from binary.
#include <string>
#include <string_view>
#include <vector>

namespace sootfit::io::instrument {

// The file's bytes; a missing, unreadable or over-large (1 GiB) file is an InputError naming it.
std::string read_file_bytes(const std::string& path);

// The first n bytes of the file ("" if it cannot be read).
std::string read_file_head(const std::string& path, std::size_t n = 65536);

// Whether the bytes (their first 64 kB) are not text: a NUL byte, or more
// than 1 in 20 control bytes other than tab, CR, LF and form feed.
bool looks_binary(std::string_view bytes);

}  // namespace sootfit::io::instrument

namespace sootfit::io::instrument {

// The lines of a text (LF or CRLF ends; a BOM removed), each without its end.
std::vector<std::string> text_lines(const std::string& text);

// The cells of a line split at `separator` (' ' = runs of blanks and tabs).
std::vector<std::string> split_line(const std::string& line, char separator);

}  // namespace sootfit::io::instrument
