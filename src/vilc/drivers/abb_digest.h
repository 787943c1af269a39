#pragma once

// HTTP digest authentication (RFC 2617), as RobotWare 6's Robot Web Services
// ask for it: the ABB stand-in checks a client's `Authorization: Digest`
// answer to its challenge (abb_standin.h). MD5 through OpenSSL's EVP.

#include <map>
#include <string>
#include <string_view>

namespace vilc {

// The lowercase hex MD5 of `text`.
std::string Md5Hex(std::string_view text);

// What a client answers for `method` and `uri` (RFC 2617, 3.2.2.1, qop=auth):
//   HA1 = MD5(user:realm:password), HA2 = MD5(method:uri),
//   response = MD5(HA1:nonce:nc:cnonce:qop:HA2).
struct DigestChallengeAnswer {
  std::string user;
  std::string realm;
  std::string password;
  std::string method;
  std::string uri;
  std::string nonce;
  std::string nc;      // nonce count, 8 hex digits
  std::string cnonce;  // the client's nonce
  std::string qop = "auth";
};
std::string DigestResponse(const DigestChallengeAnswer& answer);

// The fields of an `Authorization: Digest a="x", b=y, ...` header (empty if it
// is not a digest answer).
std::map<std::string, std::string> ParseDigestAuthorization(std::string_view header);

}  // namespace vilc
