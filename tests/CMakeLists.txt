find_package(GTest REQUIRED)
include(GoogleTest)

# The bench bed (perf/bench_bed.hpp), made anew into the build folder before the tests that read
# it (about 20 s on 2 threads): a cache left by an older engine must not stand in for this one's
# bed (the fingerprints of `bench` would then check an old bed).
add_test(NAME bench_bed_made COMMAND granlift bench-bed --remake --threads 2)
set_tests_properties(bench_bed_made PROPERTIES FIXTURES_SETUP bench_bed LABELS unit
                     TIMEOUT 600)

# One executable per tier; every test of a tier carries the tier's CTest label.
foreach(tier unit physics invariance)
  file(GLOB tier_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${tier}/*.cpp)
  if(tier_sources)
    add_executable(${tier}_tests ${tier_sources})
    target_link_libraries(${tier}_tests PRIVATE granlift_engine GTest::gtest_main)
    target_include_directories(${tier}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${tier}_tests PRIVATE
      GRANLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      GRANLIFT_BINARY="$<TARGET_FILE:granlift>")
    add_dependencies(${tier}_tests granlift)
    # One thread per test by default: ctest runs tests in parallel, and oversubscribed OpenMP
    # threads spin. Tests of thread invariance set their own counts.
    gtest_discover_tests(${tier}_tests PROPERTIES LABELS ${tier} ENVIRONMENT OMP_NUM_THREADS=1
                         FIXTURES_REQUIRED bench_bed DISCOVERY_TIMEOUT 60)
  endif()
endforeach()

# The MPI layer on 2, 3 and 4 ranks (oversubscribed on a 2-core machine; root allowed, as in CI).
if(TARGET granlift_parallel)
  file(GLOB mpi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
  add_executable(mpi_tests ${mpi_sources})
  target_link_libraries(mpi_tests PRIVATE granlift_parallel GTest::gtest)
  foreach(np 2 3 4)
    add_test(NAME mpi_np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe
                     --allow-run-as-root $<TARGET_FILE:mpi_tests>)
    # One mpirun at a time; shared memory without cross-memory attach (which containers often
    # forbid).
    set_tests_properties(mpi_np${np} PROPERTIES LABELS invariance TIMEOUT 300 RESOURCE_LOCK mpirun
                         FIXTURES_REQUIRED bench_bed
                         ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")
  endforeach()
  # `mpirun -np N granlift run`: the study and the generic run on 2 and 3 ranks give the
  # one-process files bit for bit, and resume on another rank count.
  add_test(NAME mpi_runs_on_ranks
           COMMAND /usr/bin/python3 -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/mpi
                   -p "test_*.py")
  # Alone: ranks that poll for messages slow to a crawl when another test shares the cores.
  set_tests_properties(mpi_runs_on_ranks PROPERTIES LABELS invariance TIMEOUT 600 RUN_SERIAL TRUE
                       RESOURCE_LOCK mpirun ENVIRONMENT "GRANLIFT_BINARY=$<TARGET_FILE:granlift>")
endif()

# The plotting script (Debian's python3 with numpy, matplotlib, h5py).
add_test(NAME analysis_plot_run
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/analysis
                 -p "test_*_run*.py")
set_tests_properties(analysis_plot_run PROPERTIES LABELS unit TIMEOUT 300)

# The stress state about the cylinder (analysis/bed_stress.py) on synthetic fields.
add_test(NAME analysis_bed_stress
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/analysis
                 -p "test_bed_stress.py")
set_tests_properties(analysis_bed_stress PROPERTIES LABELS unit TIMEOUT 60)

# The gap study's table (analysis/gap_table.py) on a synthetic campaign index.
add_test(NAME analysis_gap_table
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/analysis
                 -p "test_gap_table.py")
set_tests_properties(analysis_gap_table PROPERTIES LABELS unit TIMEOUT 60)

# A campaign's report (analysis/report.py) on the smoke campaign, its page opened in headless
# chromium.
add_test(NAME analysis_campaign_report
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/analysis
                 -p "test_report.py")
set_tests_properties(analysis_campaign_report PROPERTIES LABELS unit TIMEOUT 900
                     ENVIRONMENT "GRANLIFT_BINARY=$<TARGET_FILE:granlift>;OMP_NUM_THREADS=1")

# ParaView (Debian's python3-paraview, with Xvfb) opens the snapshots and fields a study writes
# and renders the grains.
add_test(NAME paraview_open_study_output
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/paraview)
set_tests_properties(paraview_open_study_output PROPERTIES LABELS unit TIMEOUT 600
                     ENVIRONMENT "GRANLIFT_BINARY=$<TARGET_FILE:granlift>;OMP_NUM_THREADS=1")

# The repository stands alone: nothing in it names a folder beside the checkout, and the physics
# contract it points to is inside it (.ci/run also builds and tests a bare clone).
add_test(NAME repository_stands_alone
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/repository)
set_tests_properties(repository_stands_alone PROPERTIES LABELS unit TIMEOUT 60)
# The README's key tables and the fuzz dictionary against the configs' field tables.
add_test(NAME repository_readme_keys
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/repository/readme_keys.py
                 --binary $<TARGET_FILE:granlift>)
set_tests_properties(repository_readme_keys PROPERTIES LABELS unit TIMEOUT 60)

# A real one-node SLURM (slurm-wlm, munge; root): the cluster fixture itself, and a campaign's
# emitted job array with a requeued and a warned task giving the local campaign's bits.
add_test(NAME slurm_campaign
         COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/tests/slurm)
set_tests_properties(slurm_campaign PROPERTIES LABELS invariance TIMEOUT 600
                     FIXTURES_REQUIRED bench_bed
                     ENVIRONMENT "GRANLIFT_BINARY=$<TARGET_FILE:granlift>;OMP_NUM_THREADS=1")

# Bitwise fingerprints of the bench run, and of tiny lid, lid_no_gravity and free-surface studies,
# on 1 and 2 threads, against tests/regression/fingerprints.json: a change that alters results
# fails here until it records new fingerprints (fingerprints.py --update) and says why.
# With MPI, the benchmark on 2 and 3 ranks must give the one-rank bits too.
if(TARGET granlift_parallel)
  set(fingerprint_ranks --ranks 2,3)
endif()
add_test(NAME regression_fingerprints
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/regression/fingerprints.py
                 --binary $<TARGET_FILE:granlift> ${fingerprint_ranks})
set_tests_properties(regression_fingerprints PROPERTIES LABELS regression TIMEOUT 600
                     FIXTURES_REQUIRED bench_bed RESOURCE_LOCK mpirun)
