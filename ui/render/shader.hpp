// GLSL programs from the embedded shaders/ files. Compile and link failures return the
// driver's log in the error, naming the file, so they are never silent.
#pragma once

#include <string>
#include <string_view>

#include "core/model/result.hpp"
#include "ui/render/gl.hpp"

namespace icocal::ui {

/// Where shader sources come from: the embedded copies, or a directory that overrides them.
struct ShaderSources {
  std::string override_directory;  ///< empty: embedded; else read <dir>/<name> from disk

  /// Source of shaders/<name> ("sphere.frag").
  Result<std::string> load(std::string_view name) const;
};

/// Compiles one shader stage; the error carries the name and the info log.
Result<GLuint> compileShader(GLenum stage, std::string_view source, std::string_view name);

/// A linked program that owns its GL object.
class ShaderProgram {
 public:
  ShaderProgram() = default;
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;
  ShaderProgram(ShaderProgram&& o) noexcept : id_(o.id_) { o.id_ = 0; }
  ShaderProgram& operator=(ShaderProgram&& o) noexcept;
  ~ShaderProgram();

  /// Compiles and links <vertex> and <fragment> from the sources.
  static Result<ShaderProgram> build(const ShaderSources& sources, std::string_view vertex,
                                     std::string_view fragment);
  /// Links already compiled stages (they are deleted afterwards).
  static Result<ShaderProgram> link(GLuint vertex, GLuint fragment, std::string_view name);

  GLuint id() const { return id_; }
  /// Location of a uniform (−1 when the driver optimised it away).
  GLint uniform(const char* name) const { return glGetUniformLocation(id_, name); }

 private:
  GLuint id_ = 0;
};

}  // namespace icocal::ui
