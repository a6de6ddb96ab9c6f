#pragma once

#include <stdexcept>
#include <string>

namespace mantafsi::render {

/// Bad input to the renderer or an I/O failure (unreadable snapshot, image too large, no GL
/// context). The message is written for the user: it names the field or file and the fix.
class RenderError : public std::runtime_error {
  public:
    explicit RenderError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace mantafsi::render
