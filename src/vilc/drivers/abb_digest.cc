#include "vilc/drivers/abb_digest.h"

#include <openssl/evp.h>

#include <memory>

#include <fmt/format.h>

namespace vilc {

std::string Md5Hex(std::string_view text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> context(EVP_MD_CTX_new(),
                                                                        &EVP_MD_CTX_free);
  if (!context || EVP_DigestInit_ex(context.get(), EVP_md5(), nullptr) != 1 ||
      EVP_DigestUpdate(context.get(), text.data(), text.size()) != 1 ||
      EVP_DigestFinal_ex(context.get(), digest, &size) != 1) {
    return {};
  }
  std::string hex;
  for (unsigned int i = 0; i < size; ++i) {
    hex += fmt::format("{:02x}", digest[i]);
  }
  return hex;
}

std::string DigestResponse(const DigestChallengeAnswer& answer) {
  const std::string ha1 = Md5Hex(answer.user + ":" + answer.realm + ":" + answer.password);
  const std::string ha2 = Md5Hex(answer.method + ":" + answer.uri);
  return Md5Hex(ha1 + ":" + answer.nonce + ":" + answer.nc + ":" + answer.cnonce + ":" +
                answer.qop + ":" + ha2);
}

std::map<std::string, std::string> ParseDigestAuthorization(std::string_view header) {
  std::map<std::string, std::string> fields;
  constexpr std::string_view kScheme = "Digest ";
  if (header.substr(0, kScheme.size()) != kScheme) {
    return fields;
  }
  size_t pos = kScheme.size();
  while (pos < header.size()) {
    while (pos < header.size() && (header[pos] == ' ' || header[pos] == ',')) {
      ++pos;
    }
    const size_t equals = header.find('=', pos);
    if (equals == std::string_view::npos) {
      break;
    }
    const std::string key(header.substr(pos, equals - pos));
    pos = equals + 1;
    std::string value;
    if (pos < header.size() && header[pos] == '"') {
      const size_t close = header.find('"', pos + 1);
      if (close == std::string_view::npos) {
        return {};
      }
      value = header.substr(pos + 1, close - pos - 1);
      pos = close + 1;
    } else {
      const size_t comma = header.find(',', pos);
      value = header.substr(pos, comma == std::string_view::npos ? comma : comma - pos);
      pos = comma == std::string_view::npos ? header.size() : comma;
    }
    fields[key] = value;
  }
  return fields;
}

}  // namespace vilc
