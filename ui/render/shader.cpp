#include "ui/render/shader.hpp"

#include <fstream>
#include <sstream>
#include <vector>

#include "ui/render/embedded.hpp"

namespace icocal::ui {

Result<std::string> ShaderSources::load(std::string_view name) const {
  if (!override_directory.empty()) {
    const std::string path = override_directory + "/" + std::string(name);
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{"cannot read shader " + path + ": check --shader-dir"};
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }
  const auto embedded = embeddedFile("shaders/" + std::string(name));
  if (!embedded) return Error{"shader shaders/" + std::string(name) + " is not embedded: rebuild"};
  return std::string(*embedded);
}

Result<GLuint> compileShader(GLenum stage, std::string_view source, std::string_view name) {
  const GLuint shader = glCreateShader(stage);
  const char* text = source.data();
  const GLint length = static_cast<GLint>(source.size());
  glShaderSource(shader, 1, &text, &length);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok == GL_TRUE) return shader;
  GLint log_length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &log_length);
  std::vector<char> log(static_cast<std::size_t>(std::max(log_length, 1)), '\0');
  glGetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
  glDeleteShader(shader);
  return Error{"shader " + std::string(name) + " failed to compile:\n" + log.data()};
}

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& o) noexcept {
  if (this != &o) {
    if (id_ != 0) glDeleteProgram(id_);
    id_ = o.id_;
    o.id_ = 0;
  }
  return *this;
}

ShaderProgram::~ShaderProgram() {
  if (id_ != 0) glDeleteProgram(id_);
}

Result<ShaderProgram> ShaderProgram::link(GLuint vertex, GLuint fragment, std::string_view name) {
  ShaderProgram p;
  p.id_ = glCreateProgram();
  glAttachShader(p.id_, vertex);
  glAttachShader(p.id_, fragment);
  glLinkProgram(p.id_);
  glDetachShader(p.id_, vertex);
  glDetachShader(p.id_, fragment);
  glDeleteShader(vertex);
  glDeleteShader(fragment);
  GLint ok = GL_FALSE;
  glGetProgramiv(p.id_, GL_LINK_STATUS, &ok);
  if (ok == GL_TRUE) return p;
  GLint log_length = 0;
  glGetProgramiv(p.id_, GL_INFO_LOG_LENGTH, &log_length);
  std::vector<char> log(static_cast<std::size_t>(std::max(log_length, 1)), '\0');
  glGetProgramInfoLog(p.id_, static_cast<GLsizei>(log.size()), nullptr, log.data());
  return Error{"shader program " + std::string(name) + " failed to link:\n" + log.data()};
}

Result<ShaderProgram> ShaderProgram::build(const ShaderSources& sources, std::string_view vertex,
                                           std::string_view fragment) {
  auto vs_text = sources.load(vertex);
  if (!vs_text) return vs_text.error();
  auto fs_text = sources.load(fragment);
  if (!fs_text) return fs_text.error();
  auto vs = compileShader(GL_VERTEX_SHADER, *vs_text, vertex);
  if (!vs) return vs.error();
  auto fs = compileShader(GL_FRAGMENT_SHADER, *fs_text, fragment);
  if (!fs) {
    glDeleteShader(*vs);
    return fs.error();
  }
  return link(*vs, *fs, std::string(vertex) + " + " + std::string(fragment));
}

}  // namespace icocal::ui
