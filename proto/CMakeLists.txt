# The wire protocol: the Protobuf schema (the one source of truth for UDP and DDS), its version,
# and datagram framing with HMAC authentication. docs/protocol.md.
protobuf_generate_cpp(ARIADNE_PROTO_SRCS ARIADNE_PROTO_HDRS ariadne.proto)
idlc_generate(TARGET ariadne_dds_idl FILES ariadne_dds.idl)
add_library(ariadne_proto ${ARIADNE_PROTO_SRCS} src/address.cpp src/channel_codec.cpp src/dds_transport.cpp src/frame.cpp src/impair.cpp src/link.cpp
                          src/udp_transport.cpp)
target_include_directories(ariadne_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ariadne_proto PUBLIC protobuf::libprotobuf PUBLIC ariadne_common
                                    PRIVATE OpenSSL::Crypto CLI11::CLI11 CycloneDDS::ddsc ariadne_dds_idl)
