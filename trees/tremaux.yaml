# Trémaux's algorithm, cell by cell: every passage crossed gets a mark on the map. At each
# cell, after sensing its walls: into a cell seen before by a new passage, turn back
# through it; else take an unmarked passage (straight on, then the hand's side, then the
# other); else one marked once, the way back (a dead end turns back here); never one
# marked twice. Each passage is crossed at most twice, so it escapes any maze with an
# exit and reaches a goal that can be reached, loops included. docs/algorithms.md shows it.
description: Trémaux's algorithm, cell by cell, with passage marks on the blackboard map.

include: [lib/passages.yaml]

params:
  hand: left             # the unmarked side tried first after straight on
  move: TremauxMove

main: Tremaux

trees:
  Tremaux:
    Sequence:
      - SubTree: {id: StartCells, _autoremap: true}
      - SubTree: {id: MarkedCells, _autoremap: true}

  TremauxMove:
    Fallback:
      - SubTree: {id: BackFromOldCell, _autoremap: true}
      - SubTree: {id: AheadIfMarksBelow, _autoremap: true, below: 1}
      - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: hand, below: 1}
      - SubTree: {id: TurnIfMarksBelow, _autoremap: true, side: away, below: 1}
      - SubTree: {id: Retrace, _autoremap: true}
