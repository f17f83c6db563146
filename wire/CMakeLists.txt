# The wire protocol: the Protobuf schema (the one source of truth for UDP and DDS), its version,
# the handshake, datagram framing with HMAC authentication, the window codec and the transports
# that carry sealed datagrams (UDP with Boost.Asio, Cyclone DDS). docs/protocol.md.
# Generated as ariadne/wire/ariadne.pb.h under gen/, so that it installs beside the module's
# own headers and is included by the same path in the build tree and in an installed prefix.
set(ARIADNE_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen/ariadne/wire)
set(ARIADNE_PROTO_SRCS ${ARIADNE_PROTO_OUT}/ariadne.pb.cc)
set(ARIADNE_PROTO_HDRS ${ARIADNE_PROTO_OUT}/ariadne.pb.h)
add_custom_command(
  OUTPUT ${ARIADNE_PROTO_SRCS} ${ARIADNE_PROTO_HDRS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ARIADNE_PROTO_OUT}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${ARIADNE_PROTO_OUT} ariadne.proto
  DEPENDS ariadne.proto protobuf::protoc
  COMMENT "protoc ariadne.proto"
  VERBATIM)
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
target_include_directories(ariadne_wire PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/gen>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ariadne_wire PUBLIC protobuf::libprotobuf ariadne::common ariadne::guidance
                                   PRIVATE OpenSSL::Crypto $<BUILD_INTERFACE:Boost::headers> CycloneDDS::ddsc
                                           $<BUILD_INTERFACE:ariadne_dds_idl>)
ariadne_install_module(ariadne_wire wire)
install(FILES ${ARIADNE_PROTO_HDRS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ariadne/wire COMPONENT dev)
