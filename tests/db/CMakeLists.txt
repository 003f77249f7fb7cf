qwr_test(db_tests SANITIZER SOURCES store_test.cc LIBS qwr_db)
