# The static gwrl in an empty root (empty_root_test.sh). A gwrl that fell back to the
# shared cpp-httplib cannot run there: the test is then skipped, saying why.
if(GWRL_STATIC_LINK)
  add_test(NAME static_empty_root
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/empty_root_test.sh $<TARGET_FILE:gwrl>
                   ${PROJECT_VERSION})
else()
  add_test(NAME static_empty_root
           COMMAND sh -c "echo 'SKIP: gwrl is linked dynamically (see the configure output)'; exit 77")
endif()
set_tests_properties(static_empty_root PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS static)
