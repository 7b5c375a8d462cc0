# Writes OUT (a C++ source) holding the bytes of IN as segflux::laws::detail::kDefaultLawImage.
file(READ "${IN}" hex HEX)
string(LENGTH "${hex}" n)
math(EXPR size "${n} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" bytes "${bytes}")
file(WRITE "${OUT}.tmp" "// Generated from ${IN} by laws/embed_law_image.cmake: do not edit.\n"
  "#include <cstddef>\n#include \"default_law_image.hpp\"\n"
  "namespace segflux::laws::detail {\nalignas(8) const unsigned char kDefaultLawImage[] = {\n${bytes}\n};\n"
  "const std::size_t kDefaultLawImageSize = ${size};\n}  // namespace segflux::laws::detail\n")
file(RENAME "${OUT}.tmp" "${OUT}")
