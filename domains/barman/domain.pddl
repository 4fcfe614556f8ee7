;; Barman: a two-handed robot bartender mixes cocktails.
;;
;; Written for DUPLEX. Vocabulary (names, arities, argument types) follows the IPC 2011
;; barman formulation so that benchmark problems load unchanged; the text is our own.
;;
;; Model in brief:
;;  - a container (shot glass or shaker) is on the table or held by exactly one hand;
;;  - a shot glass is filled from a dispenser with one ingredient and leaves a residue
;;    (`used`) that only cleaning removes; a dirty shot may be refilled only with the same
;;    ingredient it held before;
;;  - a shaker has a fill level: pouring a shot into it raises the level by one step of
;;    `next`, pouring from it lowers the level by one step, emptying resets it to its
;;    empty level;
;;  - shaking turns the two ingredients of a cocktail recipe inside an unshaked shaker into
;;    that cocktail.

(define (domain barman)
  (:requirements :strips :typing)

  (:types
    hand level beverage dispenser container - object
    ingredient cocktail - beverage
    shot shaker - container)

  (:predicates
    ;; where containers are and what the hands do
    (ontable ?box - container)
    (holding ?arm - hand ?box - container)
    (handempty ?arm - hand)
    ;; what a container holds and whether it is dirty
    (empty ?box - container)
    (contains ?box - container ?drink - beverage)
    (clean ?box - container)
    (used ?box - container ?drink - beverage)
    ;; static facts: dispensers and recipes
    (dispenses ?tap - dispenser ?part - ingredient)
    (cocktail-part1 ?mix - cocktail ?part - ingredient)
    (cocktail-part2 ?mix - cocktail ?part - ingredient)
    ;; shaker fill levels; (next ?lower ?higher) orders the levels
    (shaker-empty-level ?sh - shaker ?lvl - level)
    (shaker-level ?sh - shaker ?lvl - level)
    (next ?lower ?higher - level)
    ;; whether the shaker's content has been shaken yet
    (unshaked ?sh - shaker)
    (shaked ?sh - shaker))

  ;; --- hands -------------------------------------------------------------------------

  ;; Pick a container up from the table with a free hand.
  (:action grasp
    :parameters (?arm - hand ?box - container)
    :precondition (and (handempty ?arm) (ontable ?box))
    :effect (and (holding ?arm ?box)
                 (not (handempty ?arm))
                 (not (ontable ?box))))

  ;; Put a held container back on the table.
  (:action leave
    :parameters (?arm - hand ?box - container)
    :precondition (holding ?arm ?box)
    :effect (and (ontable ?box)
                 (handempty ?arm)
                 (not (holding ?arm ?box))))

  ;; --- shot glasses --------------------------------------------------------------------

  ;; Fill a clean empty shot at a dispenser; the other hand must be free to work the tap.
  (:action fill-shot
    :parameters (?glass - shot ?part - ingredient ?arm ?other - hand ?tap - dispenser)
    :precondition (and (holding ?arm ?glass)
                       (handempty ?other)
                       (dispenses ?tap ?part)
                       (clean ?glass)
                       (empty ?glass))
    :effect (and (contains ?glass ?part)
                 (used ?glass ?part)
                 (not (empty ?glass))
                 (not (clean ?glass))))

  ;; Refill an empty shot that still carries the residue of the same ingredient.
  (:action refill-shot
    :parameters (?glass - shot ?part - ingredient ?arm ?other - hand ?tap - dispenser)
    :precondition (and (holding ?arm ?glass)
                       (handempty ?other)
                       (dispenses ?tap ?part)
                       (used ?glass ?part)
                       (empty ?glass))
    :effect (and (contains ?glass ?part)
                 (not (empty ?glass))))

  ;; Pour a held shot away; the residue (`used`) stays.
  (:action empty-shot
    :parameters (?arm - hand ?glass - shot ?drink - beverage)
    :precondition (and (holding ?arm ?glass) (contains ?glass ?drink))
    :effect (and (empty ?glass)
                 (not (contains ?glass ?drink))))

  ;; Wash an empty held shot with the other hand free.
  (:action clean-shot
    :parameters (?glass - shot ?drink - beverage ?arm ?other - hand)
    :precondition (and (holding ?arm ?glass)
                       (handempty ?other)
                       (empty ?glass)
                       (used ?glass ?drink))
    :effect (and (clean ?glass)
                 (not (used ?glass ?drink))))

  ;; --- shaker --------------------------------------------------------------------------

  ;; First pour into a clean empty shaker: it becomes unshaked and one level fuller.
  (:action pour-shot-to-clean-shaker
    :parameters (?glass - shot ?part - ingredient ?sh - shaker ?arm - hand
                 ?from ?to - level)
    :precondition (and (holding ?arm ?glass)
                       (contains ?glass ?part)
                       (clean ?sh)
                       (empty ?sh)
                       (shaker-level ?sh ?from)
                       (next ?from ?to))
    :effect (and (empty ?glass)
                 (not (contains ?glass ?part))
                 (contains ?sh ?part)
                 (unshaked ?sh)
                 (not (empty ?sh))
                 (not (clean ?sh))
                 (shaker-level ?sh ?to)
                 (not (shaker-level ?sh ?from))))

  ;; Further pours into a shaker that is not yet shaken.
  (:action pour-shot-to-used-shaker
    :parameters (?glass - shot ?part - ingredient ?sh - shaker ?arm - hand
                 ?from ?to - level)
    :precondition (and (holding ?arm ?glass)
                       (contains ?glass ?part)
                       (unshaked ?sh)
                       (shaker-level ?sh ?from)
                       (next ?from ?to))
    :effect (and (empty ?glass)
                 (not (contains ?glass ?part))
                 (contains ?sh ?part)
                 (shaker-level ?sh ?to)
                 (not (shaker-level ?sh ?from))))

  ;; Throw away a shaken cocktail; the shaker drops back to its empty level (still dirty).
  (:action empty-shaker
    :parameters (?arm - hand ?sh - shaker ?mix - cocktail ?current ?bottom - level)
    :precondition (and (holding ?arm ?sh)
                       (shaked ?sh)
                       (contains ?sh ?mix)
                       (shaker-level ?sh ?current)
                       (shaker-empty-level ?sh ?bottom))
    :effect (and (empty ?sh)
                 (not (contains ?sh ?mix))
                 (not (shaked ?sh))
                 (shaker-level ?sh ?bottom)
                 (not (shaker-level ?sh ?current))))

  ;; Wash an empty held shaker with the other hand free.
  (:action clean-shaker
    :parameters (?arm ?other - hand ?sh - shaker)
    :precondition (and (holding ?arm ?sh) (handempty ?other) (empty ?sh))
    :effect (clean ?sh))

  ;; Shake the two recipe ingredients into the cocktail.
  (:action shake
    :parameters (?mix - cocktail ?first ?second - ingredient ?sh - shaker ?arm ?other - hand)
    :precondition (and (holding ?arm ?sh)
                       (handempty ?other)
                       (unshaked ?sh)
                       (cocktail-part1 ?mix ?first)
                       (cocktail-part2 ?mix ?second)
                       (contains ?sh ?first)
                       (contains ?sh ?second))
    :effect (and (shaked ?sh)
                 (contains ?sh ?mix)
                 (not (unshaked ?sh))
                 (not (contains ?sh ?first))
                 (not (contains ?sh ?second))))

  ;; Serve one shot of the shaken cocktail; the shaker goes one level down.
  (:action pour-shaker-to-shot
    :parameters (?drink - beverage ?glass - shot ?arm - hand ?sh - shaker
                 ?current ?lower - level)
    :precondition (and (holding ?arm ?sh)
                       (shaked ?sh)
                       (contains ?sh ?drink)
                       (clean ?glass)
                       (empty ?glass)
                       (shaker-level ?sh ?current)
                       (next ?lower ?current))
    :effect (and (contains ?glass ?drink)
                 (not (clean ?glass))
                 (not (empty ?glass))
                 (shaker-level ?sh ?lower)
                 (not (shaker-level ?sh ?current)))))
