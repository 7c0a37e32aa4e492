<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="en" sourcelanguage="en">
<context>
    <name>i18n</name>
    <message numerus="yes">
        <source>{song}: %n bars at {bpm} BPM</source>
        <translation>
            <numerusform>{song}: %n bar at {bpm} BPM</numerusform>
            <numerusform>{song}: %n bars at {bpm} BPM</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Rebuild from %n source files</source>
        <translation>
            <numerusform>Rebuild from %n source file</numerusform>
            <numerusform>Rebuild from %n source files</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Rebuilding imports its %n BVH files again into a new library; the old file is kept beside it.</source>
        <translation>
            <numerusform>Rebuilding imports its %n BVH file again into a new library; the old file is kept beside it.</numerusform>
            <numerusform>Rebuilding imports its %n BVH files again into a new library; the old file is kept beside it.</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Rebuilt the library {name} from %n files</source>
        <translation>
            <numerusform>Rebuilt the library {name} from %n file</numerusform>
            <numerusform>Rebuilt the library {name} from %n files</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>The rebuilt library lacks %n files, e.g. {example}</source>
        <translation>
            <numerusform>The rebuilt library lacks %n file, e.g. {example}</numerusform>
            <numerusform>The rebuilt library lacks %n files, e.g. {example}</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>%n places</source>
        <translation>
            <numerusform>%n place</numerusform>
            <numerusform>%n places</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Imported {done} of %n files; the library has {moves} moves</source>
        <translation>
            <numerusform>Imported {done} of %n file; the library has {moves} moves</numerusform>
            <numerusform>Imported {done} of %n files; the library has {moves} moves</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>tempo shared with %n other takes</source>
        <translation>
            <numerusform>tempo shared with %n other take</numerusform>
            <numerusform>tempo shared with %n other takes</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Generated %n bars (joins: {joins})</source>
        <translation>
            <numerusform>Generated %n bar (joins: {joins})</numerusform>
            <numerusform>Generated %n bars (joins: {joins})</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>%n overlaps left, red on the timeline</source>
        <translation>
            <numerusform>%n overlap left, red on the timeline</numerusform>
            <numerusform>%n overlaps left, red on the timeline</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Canon by %n counts</source>
        <translation>
            <numerusform>Canon by %n count</numerusform>
            <numerusform>Canon by %n counts</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Travel over %n counts into bar {bar}</source>
        <translation>
            <numerusform>Travel over %n count into bar {bar}</numerusform>
            <numerusform>Travel over %n counts into bar {bar}</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Over %n counts</source>
        <translation>
            <numerusform>Over %n count</numerusform>
            <numerusform>Over %n counts</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>{name}'s, %n counts late</source>
        <translation>
            <numerusform>{name}'s, %n count late</numerusform>
            <numerusform>{name}'s, %n counts late</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>%n past the stage's edge (nothing on it kept them apart)</source>
        <translation>
            <numerusform>%n past the stage's edge (nothing on it kept them apart)</numerusform>
            <numerusform>%n past the stage's edge (nothing on it kept them apart)</numerusform>
        </translation>
    </message>
</context>
</TS>
