# Read by CTest after the discovered tests (TEST_INCLUDE_FILES, tests/CMakeLists.txt): the
# slowest tests with their rough seconds under the sanitizers, so that `ctest -j` starts them
# first on a fresh build (ctest learns the costs only after a run) and no long test is left alone
# on one core at the end. A name that no longer exists is ignored; only the order matters.
set(topovox_slow_tests
  [=[core.Cgal/RealMesh.EveryTargetKeepsItsGuaranteeInRandomPoses/"bunny00"]=] 30
  [=[core.OracleAdversarial.EnginesEqualTheOracle]=] 26
  [=[server.Process.RemoteRasterizeWritesByteIdenticalFilesToTheLocalRun]=] 17
  [=[core.Determinism.ResultIsIdenticalWithOneAndTwoThreads]=] 17
  [=[server.Process.RemoteCliWritesByteIdenticalFilesToTheLocalRun]=] 12
  [=[core.Tessellation.SphereRefinedInACapKeepsTheVoxelsWhereTheSurfacesCoincide]=] 11
  [=[server.Shards.AServerKilledMidStreamLosesNoVoxelsAndAddsNone]=] 11
  [=[core.CheckSeparation.AgreesWithABruteForceFillOnRandomlyHoledCovers]=] 10
  [=[core.Projection.GivesTheSameVoxelsAsEmbree]=] 10
  [=[core.Cover.EqualsExactReferenceOnRandomQuarterLatticeTriangles]=] 9
  [=[core.Degenerate.LatticePlaneBoxesMatchTheExactPerturbationOracle]=] 9
  [=[server.Service.SlowReaderPausesTheEngineWithBoundedServerMemory]=] 9
  [=[core.TunnelFree.EachTargetKeepsItsTunnelPromiseOnRealMeshesInRandomPoses]=] 8
  [=[core.Cgal/RealMesh.EveryTargetKeepsItsGuaranteeInRandomPoses/"fandisk"]=] 7
  [=[server.Process.PythonClientDecodesTheSameVoxelsAsTheCppClient]=] 7
  [=[core.Separation.EveryTargetKeepsItsGuaranteeOnProceduralMeshesInRandomPoses]=] 7
  [=[core.Degenerate.LatticeAlignedShapesHaveNoHolesForEveryTarget]=] 7
  [=[server.Shards.RegionsOnThreeServersMergeIntoTheLocalFiles]=] 6
  [=[core.Center.ResultIsIndependentOfThreadsAndTileSize]=] 6
  [=[e2e.Cli.VerifyAcceptsEveryTargetsResultAndRejectsAHoledOne]=] 6
  [=[server.Process.SigtermFinishesJobsInFlightRefusesNewOnesAndExitsZero]=] 6
  [=[core.Curves.SheetsAre26ConnectedAndFaces6ConnectedInEveryBasis]=] 6
  [=[core.Tiling.TileSizeDoesNotChangeTheVoxelSet]=] 6
  [=[core.ShortRays.GiveTheSameVoxelsAsLongRays]=] 5)
list(LENGTH topovox_slow_tests n)
math(EXPR last "${n} - 1")
foreach(i RANGE 0 ${last} 2)
  math(EXPR j "${i} + 1")
  list(GET topovox_slow_tests ${i} name)
  list(GET topovox_slow_tests ${j} seconds)
  set_tests_properties("${name}" PROPERTIES COST ${seconds})
endforeach()
