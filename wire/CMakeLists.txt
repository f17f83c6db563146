# The wire protocol: the Protobuf schema (the one source of truth for UDP and DDS), its version,
# the handshake, datagram framing with HMAC authentication, the window codec and the transports
# that carry sealed datagrams (UDP with Boost.Asio, Cyclone DDS). docs/protocol.md.
protobuf_generate_cpp(ARIADNE_PROTO_SRCS ARIADNE_PROTO_HDRS ariadne.proto)
idlc_generate(TARGET ariadne_dds_idl FILES ariadne_dds.idl)
add_library(ariadne_wire ${ARIADNE_PROTO_SRCS}
  src/channel_codec.cpp
  src/dds_transport.cpp
  src/frame.cpp
  src/handshake.cpp
  src/link.cpp
  src/transport.cpp
  src/udp_transport.cpp
)
add_library(ariadne::wire ALIAS ariadne_wire)
target_include_directories(ariadne_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ariadne_wire PUBLIC protobuf::libprotobuf ariadne::common ariadne::guidance
                                   PRIVATE OpenSSL::Crypto Boost::headers CycloneDDS::ddsc ariadne_dds_idl)
